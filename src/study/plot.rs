//! `study.png`: L-infinity error against wall time, log-log, one colour per series
//! (backend / kernel / Laplacian), each point labelled by its resolution `dx`. Drawn directly
//! with the render module's bitmap font: the plotting crates need system font machinery to
//! draw text, which a headless machine may lack.

use image::{Rgba, RgbaImage};

use super::{series_label, Row};
use crate::render::overlay::{draw_text, text_width};

const W: u32 = 960;
const H: u32 = 640;
const LEFT: i64 = 90;
const RIGHT: i64 = 250;
const TOP: i64 = 50;
const BOTTOM: i64 = 70;

const PALETTE: [[u8; 4]; 8] = [
    [31, 119, 180, 255],
    [255, 127, 14, 255],
    [44, 160, 44, 255],
    [214, 39, 40, 255],
    [148, 103, 189, 255],
    [140, 86, 75, 255],
    [227, 119, 194, 255],
    [23, 190, 207, 255],
];
const INK: [u8; 4] = [20, 20, 20, 255];
const GRID: [u8; 4] = [225, 225, 225, 255];

fn put(img: &mut RgbaImage, x: i64, y: i64, c: [u8; 4]) {
    if x >= 0 && y >= 0 && (x as u32) < img.width() && (y as u32) < img.height() {
        img.put_pixel(x as u32, y as u32, Rgba(c));
    }
}

fn hline(img: &mut RgbaImage, x0: i64, x1: i64, y: i64, c: [u8; 4]) {
    (x0..=x1).for_each(|x| put(img, x, y, c));
}

fn vline(img: &mut RgbaImage, x: i64, y0: i64, y1: i64, c: [u8; 4]) {
    (y0..=y1).for_each(|y| put(img, x, y, c));
}

/// Decade range covering the positive values.
fn decades(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| *v > 0.0 && v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (-1.0, 0.0);
    }
    let (a, b) = (lo.log10().floor(), hi.log10().ceil());
    if a == b {
        (a - 1.0, b)
    } else {
        (a, b)
    }
}

/// Draw the plot of `rows` (title above it).
pub fn draw(rows: &[Row], title: &str) -> RgbaImage {
    let mut img = RgbaImage::from_pixel(W, H, Rgba([255, 255, 255, 255]));
    let (x0, x1) = decades(rows.iter().map(|r| r.wall_seconds));
    let (y0, y1) = decades(rows.iter().map(|r| r.linf));
    let (pw, ph) = (W as i64 - LEFT - RIGHT, H as i64 - TOP - BOTTOM);
    let px = |v: f64| LEFT + ((v.log10() - x0) / (x1 - x0) * pw as f64).round() as i64;
    let py = |v: f64| TOP + ph - ((v.log10() - y0) / (y1 - y0) * ph as f64).round() as i64;
    // Decade grid and labels.
    for d in x0 as i64..=x1 as i64 {
        let x = px(10f64.powi(d as i32));
        vline(&mut img, x, TOP, TOP + ph, GRID);
        let label = format!("1e{d}");
        draw_text(
            &mut img,
            &label,
            x - text_width(&label, 1) as i64 / 2,
            TOP + ph + 8,
            1,
            INK,
        );
    }
    for d in y0 as i64..=y1 as i64 {
        let y = py(10f64.powi(d as i32));
        hline(&mut img, LEFT, LEFT + pw, y, GRID);
        let label = format!("1e{d}");
        draw_text(
            &mut img,
            &label,
            LEFT - 8 - text_width(&label, 1) as i64,
            y - 4,
            1,
            INK,
        );
    }
    hline(&mut img, LEFT, LEFT + pw, TOP + ph, INK);
    vline(&mut img, LEFT, TOP, TOP + ph, INK);
    draw_text(&mut img, title, LEFT, 16, 2, INK);
    let xl = "wall time [s]";
    draw_text(
        &mut img,
        xl,
        LEFT + pw / 2 - text_width(xl, 1) as i64 / 2,
        TOP + ph + 30,
        1,
        INK,
    );
    draw_text(&mut img, "L-inf error", 8, TOP - 16, 1, INK);

    let mut series: Vec<String> = Vec::new();
    for r in rows {
        let s = series_label(r);
        if !series.contains(&s) {
            series.push(s);
        }
    }
    for r in rows {
        if !(r.wall_seconds > 0.0 && r.linf > 0.0) {
            continue;
        }
        let c = PALETTE[series
            .iter()
            .position(|s| *s == series_label(r))
            .unwrap_or(0)
            % PALETTE.len()];
        let (x, y) = (px(r.wall_seconds), py(r.linf));
        // Squares for the CPU, diamonds for the GPU.
        for dy in -3i64..=3 {
            for dx in -3i64..=3 {
                if r.backend == "cpu" || dx.abs() + dy.abs() <= 3 {
                    put(&mut img, x + dx, y + dy, c);
                }
            }
        }
        if let Some(d) = r.get("dx") {
            draw_text(&mut img, d, x + 5, y - 10, 1, c);
        }
    }
    // Legend.
    let lx = LEFT + pw + 20;
    for (n, s) in series.iter().enumerate() {
        let y = TOP + 10 + n as i64 * 18;
        let c = PALETTE[n % PALETTE.len()];
        for dy in -3i64..=3 {
            for dx in -3i64..=3 {
                put(&mut img, lx + dx, y + 4 + dy, c);
            }
        }
        draw_text(&mut img, s, lx + 10, y, 1, INK);
    }
    let note_y = TOP + 20 + series.len() as i64 * 18;
    draw_text(&mut img, "square: cpu (f64)", lx, note_y, 1, INK);
    draw_text(&mut img, "diamond: gpu (f32)", lx, note_y + 14, 1, INK);
    draw_text(&mut img, "labels: dx", lx, note_y + 28, 1, INK);
    img
}
