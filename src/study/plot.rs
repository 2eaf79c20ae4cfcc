//! `study.png`: L-infinity error against wall time, log-log (plotters), one colour per series
//! (backend / kernel / Laplacian), squares for the CPU and diamonds for the GPU. Each point
//! is labelled by the settings that vary within the study besides the series (`dx`, `h/dx`,
//! `C_th`, or whatever `--vary` named); a label that would overlap another label or a marker,
//! or leave the plot, is left out (study.md lists every point).

use image::RgbaImage;
use plotters::prelude::*;

use super::{series_label, Row};
use crate::error::Result;
use crate::plot::{plot_err, FAMILY, PALETTE};

const W: u32 = 1100;
const H: u32 = 700;

/// Short name of a varied key in a label.
fn short(key: &str) -> String {
    match key {
        "dx" => "dx".into(),
        "h_over_dx" | "h" | "sph.h_over_dx" => "h/dx".into(),
        "c_th" | "C_th" | "time.c_th" => "C_th".into(),
        k if k.starts_with("blocks.") && k.ends_with(".dx") => "dx".into(),
        k => k.rsplit('.').next().unwrap_or(k).to_string(),
    }
}

/// Keys that the series label already shows.
fn in_series(key: &str) -> bool {
    matches!(
        key,
        "kernel" | "sph.kernel" | "laplacian" | "heat.laplacian"
    )
}

/// Each row's point label: the settings that differ between rows, outside the series.
pub fn labels(rows: &[Row]) -> Vec<String> {
    let mut varying: Vec<String> = Vec::new();
    for r in rows {
        for (k, v) in &r.settings {
            if !in_series(k)
                && !varying.contains(k)
                && rows.iter().any(|o| o.get(k).is_some_and(|w| w != v))
            {
                varying.push(k.clone());
            }
        }
    }
    rows.iter()
        .map(|r| {
            varying
                .iter()
                .filter_map(|k| r.get(k).map(|v| format!("{} {v}", short(k))))
                .collect::<Vec<_>>()
                .join(", ")
        })
        .collect()
}

/// Decade range covering the positive values.
fn decades(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| *v > 0.0 && v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (0.1, 1.0);
    }
    let (a, b) = (lo.log10().floor(), hi.log10().ceil());
    let b = if a == b { b + 1.0 } else { b };
    (10f64.powf(a), 10f64.powf(b))
}

type Rect = (i32, i32, i32, i32);

fn overlaps(a: Rect, b: Rect) -> bool {
    a.0 < b.2 && b.0 < a.2 && a.1 < b.3 && b.1 < a.3
}

/// Draw the plot of `rows` (title above it).
pub fn draw(rows: &[Row], title: &str) -> Result<RgbaImage> {
    let (x0, x1) = decades(rows.iter().map(|r| r.wall_seconds));
    let (y0, y1) = decades(rows.iter().map(|r| r.linf));
    let mut series: Vec<String> = Vec::new();
    for r in rows {
        let s = series_label(r);
        if !series.contains(&s) {
            series.push(s);
        }
    }
    let texts = labels(rows);
    crate::plot::draw(W, H, |root| {
        let mut chart = ChartBuilder::on(&root)
            .caption(title, (FAMILY, 22))
            .margin(14)
            .x_label_area_size(50)
            .y_label_area_size(80)
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .x_desc("wall time [s]")
            .y_desc("L-inf error")
            .label_style((FAMILY, 13))
            .axis_desc_style((FAMILY, 15))
            .x_label_formatter(&|v| format!("{v:.0e}"))
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .light_line_style(RGBColor(238, 238, 238))
            .draw()
            .map_err(plot_err)?;
        let colour = |r: &Row| {
            PALETTE[series
                .iter()
                .position(|s| *s == series_label(r))
                .unwrap_or(0)
                % PALETTE.len()]
        };
        for (n, s) in series.iter().enumerate() {
            let c = PALETTE[n % PALETTE.len()];
            let pts: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| series_label(r) == *s && r.wall_seconds > 0.0 && r.linf > 0.0)
                .map(|r| (r.wall_seconds, r.linf))
                .collect();
            let cpu = s.starts_with("cpu");
            chart
                .draw_series(pts.iter().map(|&p| -> DynElement<_, _> {
                    if cpu {
                        Rectangle::new(
                            [(p.0 / 1.04, p.1 / 1.04), (p.0 * 1.04, p.1 * 1.04)],
                            c.filled(),
                        )
                        .into_dyn()
                    } else {
                        TriangleMarker::new(p, 6, c.filled()).into_dyn()
                    }
                }))
                .map_err(plot_err)?
                .label(format!(
                    "{s} ({})",
                    if cpu {
                        "f64, squares"
                    } else {
                        "f32, triangles"
                    }
                ))
                .legend(move |(x, y)| Rectangle::new([(x, y - 4), (x + 8, y + 4)], c.filled()));
        }
        // Labels beside their points, never over another label or off the plot.
        let font = (FAMILY, 11).into_font();
        let (px, py) = chart.plotting_area().get_pixel_range();
        // Every marker is an obstacle too, so labels never hide points.
        let mut placed: Vec<Rect> = rows
            .iter()
            .filter(|r| r.wall_seconds > 0.0 && r.linf > 0.0)
            .map(|r| {
                let (x, y) = chart.backend_coord(&(r.wall_seconds, r.linf));
                (x - 6, y - 6, x + 6, y + 6)
            })
            .collect();
        let mut order: Vec<usize> = (0..rows.len()).collect();
        // Cheapest runs first: they cluster at the left.
        order.sort_by(|&a, &b| rows[a].wall_seconds.total_cmp(&rows[b].wall_seconds));
        for i in order {
            let r = &rows[i];
            if texts[i].is_empty() || !(r.wall_seconds > 0.0 && r.linf > 0.0) {
                continue;
            }
            let (x, y) = chart.backend_coord(&(r.wall_seconds, r.linf));
            let (w, h) = root
                .estimate_text_size(&texts[i], &TextStyle::from(font.clone()))
                .map_err(plot_err)?;
            let (w, h) = (w as i32, h as i32);
            for (dx, dy) in [
                (8, -h / 2),
                (8, -h - 3),
                (8, 3),
                (-w - 8, -h / 2),
                (-w - 8, -h - 3),
                (-w - 8, 3),
            ] {
                let rect = (x + dx, y + dy, x + dx + w, y + dy + h);
                // One pixel of air around a label.
                let padded = (rect.0 - 1, rect.1 - 1, rect.2 + 1, rect.3 + 1);
                let inside = rect.0 >= px.start
                    && rect.2 <= px.end
                    && rect.1 >= py.start
                    && rect.3 <= py.end;
                if inside && !placed.iter().any(|&p| overlaps(p, padded)) {
                    placed.push(padded);
                    root.draw(&Text::new(
                        texts[i].clone(),
                        (rect.0, rect.1),
                        font.clone().color(&colour(r)),
                    ))
                    .map_err(plot_err)?;
                    break;
                }
            }
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font((FAMILY, 13))
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .draw()
            .map_err(plot_err)?;
        Ok(())
    })
}
