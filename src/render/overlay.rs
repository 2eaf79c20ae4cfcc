//! The image's layout, the colour bar with tick labels, and text (the public-domain 8x8
//! bitmap font of the `font8x8` crate, MIT licensed), drawn on the host after read-back so
//! the bar uses exactly the shader's lookup table and the text is pixel-exact.

use image::RgbaImage;

use super::camera::Rect;
use super::colormap::Colormap;

pub const BACKGROUND: [u8; 4] = [255, 255, 255, 255];
pub const INK: [u8; 4] = [0, 0, 0, 255];

/// Where everything goes in an image of a given size.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    pub width: u32,
    pub height: u32,
    /// Font magnification: glyphs are `8 * scale` pixels square.
    pub scale: u32,
    /// The header strip: time on the left, field name and unit on the right.
    pub header: Rect,
    /// Where the particles are drawn.
    pub plot: Rect,
    /// The colour bar itself (its top row is the range's maximum, its bottom row the minimum).
    pub bar: Rect,
}

/// Image limits, set with the scene's image requests.
pub use crate::scene::images::{MAX_SIZE, MIN_SIZE};

impl Layout {
    pub fn new(width: u32, height: u32) -> Layout {
        let scale = if height >= 600 && width >= 800 { 2 } else { 1 };
        let pad = 4 * scale;
        let glyph = 8 * scale;
        let header = Rect {
            x: 0,
            y: 0,
            w: width,
            h: glyph + 2 * pad,
        };
        // Bar, tick marks and up to 9 characters of tick label.
        let panel = 2 * pad + 12 * scale + 3 * scale + pad + 9 * glyph;
        let plot = Rect {
            x: 0,
            y: header.h,
            w: width.saturating_sub(panel).max(1),
            h: height.saturating_sub(header.h).max(1),
        };
        let bar_top = header.h + glyph;
        let bar = Rect {
            x: plot.w + pad,
            y: bar_top,
            w: 12 * scale,
            h: height.saturating_sub(bar_top + glyph).max(2),
        };
        Layout {
            width,
            height,
            scale,
            header,
            plot,
            bar,
        }
    }
}

fn put(img: &mut RgbaImage, x: i64, y: i64, c: [u8; 4]) {
    if x >= 0 && y >= 0 && (x as u32) < img.width() && (y as u32) < img.height() {
        img.put_pixel(x as u32, y as u32, image::Rgba(c));
    }
}

fn fill(img: &mut RgbaImage, r: Rect, c: [u8; 4]) {
    for y in r.y..r.y + r.h {
        for x in r.x..r.x + r.w {
            put(img, x as i64, y as i64, c);
        }
    }
}

/// Width in pixels of `text` at `scale`.
pub fn text_width(text: &str, scale: u32) -> u32 {
    text.chars().count() as u32 * 8 * scale
}

/// Draw ASCII `text` with its top-left corner at (x, y); other characters show as `?`.
/// Pixels outside the image are dropped.
pub fn draw_text(img: &mut RgbaImage, text: &str, x: i64, y: i64, scale: u32, c: [u8; 4]) {
    let s = scale as i64;
    for (n, ch) in text.chars().enumerate() {
        let code = if ch.is_ascii() {
            ch as usize
        } else {
            b'?' as usize
        };
        let glyph = font8x8::legacy::BASIC_LEGACY[code];
        let x0 = x + n as i64 * 8 * s;
        for (row, bits) in glyph.iter().enumerate() {
            for col in 0..8 {
                if bits & (1 << col) != 0 {
                    for dy in 0..s {
                        for dx in 0..s {
                            put(img, x0 + col * s + dx, y + row as i64 * s + dy, c);
                        }
                    }
                }
            }
        }
    }
}

/// Round tick values inside `[lo, hi]`: multiples of 1, 2, 2.5 or 5 times a power of ten,
/// the step chosen so there are about `target` intervals (at least two ticks whenever the
/// range is not empty). Returns the ticks and the step.
pub fn nice_ticks(lo: f64, hi: f64, target: usize) -> (Vec<f64>, f64) {
    let span = hi - lo;
    if !(span > 0.0 && span.is_finite()) {
        return (vec![lo], 0.0);
    }
    let raw = span / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let mut steps: Vec<f64> = [1.0, 2.0, 2.5, 5.0, 10.0].iter().map(|m| m * mag).collect();
    // About as many intervals as asked (at most a third more), never fewer than two ticks.
    steps.retain(|&st| st >= raw * 0.75);
    for st in steps
        .iter()
        .copied()
        .chain([mag * 0.5, mag * 0.2, mag * 0.1])
    {
        let first = (lo / st - 1e-9).ceil();
        let last = (hi / st + 1e-9).floor();
        if last - first >= 1.0 {
            let ticks = (first as i64..=last as i64)
                .map(|k| {
                    let v = k as f64 * st;
                    // No "-0".
                    if v == 0.0 {
                        0.0
                    } else {
                        v
                    }
                })
                .collect();
            return (ticks, st);
        }
    }
    (vec![lo, hi], span)
}

/// A tick value with just the decimals its step needs (`2.5e-3` steps get one more).
pub fn format_tick(v: f64, step: f64) -> String {
    let mag = v.abs().max(step.abs());
    if mag != 0.0 && !(1e-3..1e5).contains(&mag) {
        return format!("{v:.2e}");
    }
    if step <= 0.0 || !step.is_finite() {
        return format!("{v:.3}");
    }
    let mut decimals = (-step.log10().floor()).max(0.0) as usize;
    // 0.25, 2.5e-2...: the step itself needs one more digit.
    let scaled = step / 10f64.powi(-(decimals as i32));
    if (scaled - scaled.round()).abs() > 1e-6 {
        decimals += 1;
    }
    let s = format!("{v:.decimals$}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_string()
    } else {
        s
    }
}

/// Simulated time with up to six significant digits.
pub fn format_time(t: f64) -> String {
    if t == 0.0 {
        return "0".into();
    }
    if !(1e-3..1e6).contains(&t.abs()) {
        return format!("{t:.4e}");
    }
    let decimals = (5.0 - t.abs().log10().floor()).clamp(0.0, 8.0) as usize;
    let s = format!("{t:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// What the overlay says.
pub struct Labels<'a> {
    /// e.g. "temperature [K]".
    pub caption: &'a str,
    /// e.g. "t = 0.1".
    pub time: &'a str,
    pub range: (f64, f64),
    /// Isotherm levels, marked on the bar.
    pub contours: &'a [f64],
}

/// Clear the header and the colour bar panel, then draw the bar, its ticks and the labels.
pub fn draw(img: &mut RgbaImage, layout: &Layout, colormap: Colormap, labels: &Labels) {
    let s = layout.scale;
    let pad = 4 * s;
    fill(img, layout.header, BACKGROUND);
    let panel = Rect {
        x: layout.plot.w,
        y: layout.header.h,
        w: layout.width.saturating_sub(layout.plot.w),
        h: layout.height.saturating_sub(layout.header.h),
    };
    fill(img, panel, BACKGROUND);

    draw_text(img, labels.time, pad as i64, pad as i64, s, INK);
    let cw = text_width(labels.caption, s) as i64;
    draw_text(
        img,
        labels.caption,
        (layout.width as i64 - pad as i64 - cw)
            .max(pad as i64 + text_width(labels.time, s) as i64 + 8 * s as i64),
        pad as i64,
        s,
        INK,
    );

    let lut = colormap.lut();
    let bar = layout.bar;
    let rows = bar.h.max(2);
    for r in 0..rows {
        let u = 1.0 - r as f64 / (rows - 1) as f64;
        let c = lut[Colormap::index(u)];
        fill(
            img,
            Rect {
                x: bar.x,
                y: bar.y + r,
                w: bar.w,
                h: 1,
            },
            [c[0], c[1], c[2], 255],
        );
    }
    let (lo, hi) = labels.range;
    let row_of = |v: f64| -> i64 {
        let u = ((v - lo) / (hi - lo)).clamp(0.0, 1.0);
        bar.y as i64 + ((1.0 - u) * (rows - 1) as f64).round() as i64
    };
    // Isotherm levels as lines across the bar (inside it, so the end colours stay visible),
    // black or white as the composite pass draws them.
    for &level in labels.contours {
        if level > lo && level < hi {
            let y = row_of(level);
            let c = lut[Colormap::index((level - lo) / (hi - lo))];
            let luminance =
                (0.2126 * c[0] as f64 + 0.7152 * c[1] as f64 + 0.0722 * c[2] as f64) / 255.0;
            let line = if luminance < 0.25 { BACKGROUND } else { INK };
            for x in bar.x + s..bar.x + bar.w - s {
                put(img, x as i64, y, line);
            }
        }
    }
    // Outline just outside the bar.
    let (x0, x1) = (bar.x as i64 - 1, (bar.x + bar.w) as i64);
    let (y0, y1) = (bar.y as i64 - 1, (bar.y + rows) as i64);
    for x in x0..=x1 {
        put(img, x, y0, INK);
        put(img, x, y1, INK);
    }
    for y in y0..=y1 {
        put(img, x0, y, INK);
        put(img, x1, y, INK);
    }
    let (ticks, step) = nice_ticks(lo, hi, 4);
    for v in ticks {
        let y = row_of(v);
        for x in x1 + 1..x1 + 1 + 3 * s as i64 {
            put(img, x, y, INK);
        }
        let text = format_tick(v, step);
        draw_text(
            img,
            &text,
            x1 + 1 + 3 * s as i64 + pad as i64,
            y - 4 * s as i64,
            s,
            INK,
        );
    }
}
