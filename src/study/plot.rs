//! `study.png`: L-infinity error against wall time, log-log (plotters), one colour per series
//! (backend / kernel / Laplacian), squares for the CPU and triangles for the GPU. A study
//! with quantities (`[[reference]]` bands, cylinder measures: a scene judged without a closed
//! form) draws instead one panel per quantity, its value against wall time (log time, linear
//! value), each band of that quantity a shaded horizontal strip. Each point is labelled by
//! the settings that vary within the study besides the series (`dx`, `h/dx`, `C_th`, or
//! whatever `--vary` named); a label that would overlap another label or a marker, or leave
//! the plot, is left out (study.md lists every point).

use image::RgbaImage;
use plotters::prelude::*;

use super::{series_label, Row};
use crate::error::Result;
use crate::plot::{plot_err, FAMILY, PALETTE};

/// The fill of a reference band (a light amber no series uses) and its edges.
pub const BAND: RGBColor = RGBColor(255, 229, 153);
pub const BAND_EDGE: RGBColor = RGBColor(191, 144, 0);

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

/// The series of `rows`, in first-seen order.
fn series_of(rows: &[Row]) -> Vec<String> {
    let mut series: Vec<String> = Vec::new();
    for r in rows {
        let s = series_label(r);
        if !series.contains(&s) {
            series.push(s);
        }
    }
    series
}

/// Each row's colour: its series' palette entry.
fn colours(rows: &[Row], series: &[String]) -> Vec<RGBColor> {
    rows.iter()
        .map(|r| {
            PALETTE[series
                .iter()
                .position(|s| *s == series_label(r))
                .unwrap_or(0)
                % PALETTE.len()]
        })
        .collect()
}

/// A series' legend entry: its label and how its points are drawn.
fn legend_text(series: &str, cpu: bool) -> String {
    format!(
        "{series} ({})",
        if cpu {
            "f64, squares"
        } else {
            "f32, triangles"
        }
    )
}

fn overlaps(a: Rect, b: Rect) -> bool {
    a.0 < b.2 && b.0 < a.2 && a.1 < b.3 && b.1 < a.3
}

/// Draw the plot of `rows` (title above it).
pub fn draw(rows: &[Row], title: &str) -> Result<RgbaImage> {
    let (x0, x1) = decades(rows.iter().map(|r| r.wall_seconds));
    if rows.iter().any(|r| !r.quantities.is_empty()) {
        return draw_quantities(rows, title);
    }
    let (y0, y1) = decades(rows.iter().filter_map(|r| r.linf));
    let series = series_of(rows);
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
        for (n, s) in series.iter().enumerate() {
            let c = PALETTE[n % PALETTE.len()];
            let pts: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| series_label(r) == *s && r.wall_seconds > 0.0)
                .filter_map(|r| r.linf.filter(|e| *e > 0.0).map(|e| (r.wall_seconds, e)))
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
                .label(legend_text(s, cpu))
                .legend(move |(x, y)| Rectangle::new([(x, y - 4), (x + 8, y + 4)], c.filled()));
        }
        let pts: Vec<Option<(i32, i32)>> = rows
            .iter()
            .map(|r| {
                r.linf
                    .filter(|e| r.wall_seconds > 0.0 && *e > 0.0)
                    .map(|e| chart.backend_coord(&(r.wall_seconds, e)))
            })
            .collect();
        let colours = colours(rows, &series);
        let (px, py) = chart.plotting_area().get_pixel_range();
        place_labels(&root, rows, &pts, &texts, &colours, (px, py))?;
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

type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

/// Labels beside their points (pixel coordinates, `None`: not drawn), never over another
/// label or a marker, nor outside the plotting area `(px, py)`; cheapest runs first, as they
/// cluster at the left.
fn place_labels(
    root: &Area,
    rows: &[Row],
    pts: &[Option<(i32, i32)>],
    texts: &[String],
    colours: &[RGBColor],
    (px, py): (std::ops::Range<i32>, std::ops::Range<i32>),
) -> Result<()> {
    let font = (FAMILY, 11).into_font();
    // Every marker is an obstacle too, so labels never hide points.
    let mut placed: Vec<Rect> = pts
        .iter()
        .flatten()
        .map(|&(x, y)| (x - 6, y - 6, x + 6, y + 6))
        .collect();
    let mut order: Vec<usize> = (0..rows.len()).collect();
    order.sort_by(|&a, &b| rows[a].wall_seconds.total_cmp(&rows[b].wall_seconds));
    for i in order {
        let Some((x, y)) = pts[i] else { continue };
        if texts[i].is_empty() {
            continue;
        }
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
            let inside =
                rect.0 >= px.start && rect.2 <= px.end && rect.1 >= py.start && rect.3 <= py.end;
            if inside && !placed.iter().any(|&p| overlaps(p, padded)) {
                placed.push(padded);
                root.draw(&Text::new(
                    texts[i].clone(),
                    (rect.0, rect.1),
                    font.clone().color(&colours[i]),
                ))
                .map_err(plot_err)?;
                break;
            }
        }
    }
    Ok(())
}

/// One panel of a quantity study: what `draw_quantities` plots.
#[derive(Clone, Debug, PartialEq)]
pub struct Panel {
    /// The `summary.json` path.
    pub quantity: String,
    /// `(row index, wall seconds, value)` of every row with a finite value and a positive
    /// wall time.
    pub points: Vec<(usize, f64, f64)>,
    /// `(min, max, source)` of each band on this quantity.
    pub bands: Vec<(f64, f64, String)>,
    /// The value axis: every point and band, with a margin.
    pub y_range: (f64, f64),
}

/// The panels of a quantity study, one per quantity in the rows' order.
pub fn panels(rows: &[Row]) -> Vec<Panel> {
    let Some(first) = rows.first() else {
        return Vec::new();
    };
    first
        .quantities
        .iter()
        .map(|(q, _)| {
            let points: Vec<(usize, f64, f64)> = rows
                .iter()
                .enumerate()
                .filter(|(_, r)| r.wall_seconds > 0.0)
                .filter_map(|(i, r)| r.quantity(q).map(|v| (i, r.wall_seconds, v)))
                .collect();
            let bands: Vec<(f64, f64, String)> = first
                .references
                .iter()
                .filter(|b| b.quantity == *q)
                .map(|b| (b.min, b.max, b.source.clone()))
                .collect();
            let (lo, hi) = points
                .iter()
                .map(|p| p.2)
                .chain(bands.iter().flat_map(|b| [b.0, b.1]))
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                    (a.min(v), b.max(v))
                });
            let y_range = if !lo.is_finite() {
                (0.0, 1.0)
            } else {
                let pad = if hi > lo {
                    0.08 * (hi - lo)
                } else {
                    0.05 * lo.abs().max(1e-30)
                };
                (lo - pad, hi + pad)
            };
            Panel {
                quantity: q.clone(),
                points,
                bands,
                y_range,
            }
        })
        .collect()
}

/// Panels of quantity against wall time (two across), each band a shaded strip with its
/// source written in it.
fn draw_quantities(rows: &[Row], title: &str) -> Result<RgbaImage> {
    let panels = panels(rows);
    let across = panels.len().clamp(1, 2);
    let down = panels.len().div_ceil(across).max(1);
    let height = 80 + 460 * down as u32;
    let (x0, x1) = decades(rows.iter().map(|r| r.wall_seconds));
    let series = series_of(rows);
    let texts = labels(rows);
    let colours = colours(rows, &series);
    crate::plot::draw(W, height, |root| {
        let root = root.titled(title, (FAMILY, 22)).map_err(plot_err)?;
        let areas = root.split_evenly((down, across));
        for (panel, area) in panels.iter().zip(&areas) {
            let (y0, y1) = panel.y_range;
            let mut chart = ChartBuilder::on(area)
                .caption(&panel.quantity, (FAMILY, 16))
                .margin(12)
                .x_label_area_size(44)
                .y_label_area_size(84)
                .build_cartesian_2d((x0..x1).log_scale(), y0..y1)
                .map_err(plot_err)?;
            chart
                .configure_mesh()
                .x_desc("wall time [s]")
                .y_desc(panel.quantity.as_str())
                .label_style((FAMILY, 12))
                .axis_desc_style((FAMILY, 14))
                .x_label_formatter(&|v| format!("{v:.0e}"))
                .y_label_formatter(&|v| format!("{v:.4e}"))
                .light_line_style(RGBColor(238, 238, 238))
                .draw()
                .map_err(plot_err)?;
            let (px, py) = chart.plotting_area().get_pixel_range();
            for (lo, hi, source) in &panel.bands {
                chart
                    .draw_series([Rectangle::new([(x0, *lo), (x1, *hi)], BAND.filled())])
                    .map_err(plot_err)?;
                for y in [*lo, *hi] {
                    chart
                        .draw_series(LineSeries::new([(x0, y), (x1, y)], BAND_EDGE))
                        .map_err(plot_err)?;
                }
                // The source above the band (below it where the band is at the top), cut to
                // the panel's width: study.md has it whole.
                let font = (FAMILY, 11).into_font();
                let room = (px.end - px.start - 12).max(0);
                let mut text = format!("band: {source}");
                let size = |t: &str| root.estimate_text_size(t, &TextStyle::from(font.clone()));
                let (mut w, h) = size(&text).map_err(plot_err)?;
                while w as i32 > room && text.chars().count() > 8 {
                    let keep = text.chars().count() - 2;
                    text = text.chars().take(keep).collect::<String>() + "…";
                    text = text.replace("……", "…");
                    w = size(&text).map_err(plot_err)?.0;
                }
                let top = chart.backend_coord(&(x0, *hi)).1;
                let bottom = chart.backend_coord(&(x0, *lo)).1;
                let y = if top - h as i32 - 3 >= py.start {
                    top - h as i32 - 3
                } else {
                    bottom + 3
                };
                root.draw(&Text::new(text, (px.start + 6, y), font.color(&BAND_EDGE)))
                    .map_err(plot_err)?;
            }
            for (n, s) in series.iter().enumerate() {
                let c = PALETTE[n % PALETTE.len()];
                let cpu = s.starts_with("cpu");
                let pts: Vec<(f64, f64)> = panel
                    .points
                    .iter()
                    .filter(|p| series_label(&rows[p.0]) == *s)
                    .map(|p| (p.1, p.2))
                    .collect();
                // Squares of fixed pixel size: the value axis is linear.
                let drawn = if cpu {
                    chart.draw_series(pts.iter().map(|&p| {
                        EmptyElement::at(p) + Rectangle::new([(-4, -4), (4, 4)], c.filled())
                    }))
                } else {
                    chart.draw_series(pts.iter().map(|&p| TriangleMarker::new(p, 6, c.filled())))
                };
                drawn
                    .map_err(plot_err)?
                    .label(legend_text(s, cpu))
                    .legend(move |(x, y)| Rectangle::new([(x, y - 4), (x + 8, y + 4)], c.filled()));
            }
            let mut pts: Vec<Option<(i32, i32)>> = vec![None; rows.len()];
            for p in &panel.points {
                pts[p.0] = Some(chart.backend_coord(&(p.1, p.2)));
            }
            place_labels(&root, rows, &pts, &texts, &colours, (px, py))?;
            // The legend in the half with fewer points and bands.
            let mid = 0.5 * (y0 + y1);
            let ys: Vec<f64> = panel
                .points
                .iter()
                .map(|p| p.2)
                .chain(panel.bands.iter().flat_map(|b| [b.0, b.1]))
                .collect();
            let high = ys.iter().filter(|y| **y > mid).count();
            chart
                .configure_series_labels()
                .position(if 2 * high > ys.len() {
                    SeriesLabelPosition::LowerRight
                } else {
                    SeriesLabelPosition::UpperRight
                })
                .label_font((FAMILY, 12))
                .background_style(WHITE.mix(0.9))
                .border_style(BLACK)
                .draw()
                .map_err(plot_err)?;
        }
        Ok(())
    })
}
