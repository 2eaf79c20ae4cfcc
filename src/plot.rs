//! Charts (`probes.png`, `study.png`) drawn with the `plotters` crate into an in-memory
//! bitmap. Text uses DejaVu Sans compiled into the binary (`assets/fonts/`, Bitstream Vera
//! licence), registered with plotters' `ab_glyph` backend: no system font is needed, so a
//! fresh headless machine draws the same labels.

use std::sync::OnceLock;

use image::RgbaImage;
use plotters::prelude::*;

use crate::error::{Error, Result};

static FONT: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");

/// The family name charts use for text.
pub const FAMILY: &str = "sans-serif";

/// Register the embedded font once per process.
fn font() -> Result<()> {
    static DONE: OnceLock<std::result::Result<(), String>> = OnceLock::new();
    DONE.get_or_init(|| {
        for style in [FontStyle::Normal, FontStyle::Bold] {
            plotters::style::register_font(FAMILY, style, FONT)
                .map_err(|_| "the embedded DejaVu Sans font is not a valid font".to_string())?;
        }
        Ok(())
    })
    .clone()
    .map_err(|e| Error::Gpu(format!("plot: {e}")))
}

/// Colours for series, in order (the matplotlib "tab10" set: distinct, print-safe).
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

pub fn plot_err(e: impl std::fmt::Display) -> Error {
    Error::Gpu(format!("plot: {e}"))
}

/// Draw into a `width x height` RGB buffer with `f`, and return it as an image.
pub fn draw(
    width: u32,
    height: u32,
    f: impl FnOnce(DrawingArea<BitMapBackend, plotters::coord::Shift>) -> Result<()>,
) -> Result<RgbaImage> {
    font()?;
    let mut rgb = vec![255u8; (width * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        f(root.clone())?;
        root.present().map_err(plot_err)?;
    }
    let rgba: Vec<u8> = rgb
        .chunks_exact(3)
        .flat_map(|p| [p[0], p[1], p[2], 255])
        .collect();
    RgbaImage::from_raw(width, height, rgba).ok_or_else(|| plot_err("buffer size"))
}

/// One line of a time-history chart.
pub struct Line {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub colour: RGBColor,
    /// Dashed (a closed form) or solid with point markers (computed).
    pub dashed: bool,
}

/// A linear chart of lines, with axis titles and a legend.
pub fn lines(
    title: &str,
    x_title: &str,
    y_title: &str,
    lines: &[Line],
    size: (u32, u32),
) -> Result<RgbaImage> {
    let finite = |v: f64| v.is_finite();
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for l in lines {
        for &(x, y) in &l.points {
            if finite(x) && finite(y) {
                x0 = x0.min(x);
                x1 = x1.max(x);
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        }
    }
    if !x0.is_finite() {
        (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
    }
    let (x0, x1) = crate::render::widen(x0, x1);
    let (y0, y1) = crate::render::widen(y0, y1);
    let pad = 0.05 * (y1 - y0);
    draw(size.0, size.1, |root| {
        let mut chart = ChartBuilder::on(&root)
            .caption(title, (FAMILY, 20))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, (y0 - pad)..(y1 + pad))
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .x_desc(x_title)
            .y_desc(y_title)
            .label_style((FAMILY, 13))
            .axis_desc_style((FAMILY, 15))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(plot_err)?;
        for l in lines {
            let c = l.colour;
            let pts: Vec<(f64, f64)> = l
                .points
                .iter()
                .copied()
                .filter(|&(x, y)| finite(x) && finite(y))
                .collect();
            if l.dashed {
                chart
                    .draw_series(DashedLineSeries::new(pts, 6, 4, c.stroke_width(2)))
                    .map_err(plot_err)?
                    .label(&l.label)
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 8, y)], c.stroke_width(2))
                    });
            } else {
                chart
                    .draw_series(LineSeries::new(pts.clone(), c.stroke_width(2)))
                    .map_err(plot_err)?
                    .label(&l.label)
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                    });
                if pts.len() <= 60 {
                    chart
                        .draw_series(pts.iter().map(|&p| Circle::new(p, 3, c.filled())))
                        .map_err(plot_err)?;
                }
            }
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .label_font((FAMILY, 13))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(plot_err)?;
        Ok(())
    })
}
