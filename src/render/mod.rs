//! Headless images of a field (temperature, or a motion field: velocity, displacement,
//! density, pressure, von Mises stress): particles as shaded spheres where the snapshot has
//! them, coloured through a colormap, with optional slice and contours, a colour bar, the
//! field's name and unit, and the simulated time; rendered offscreen with wgpu and written as
//! PNG (`docs/images.md`). What a scene asks for lives in `scene::images`.
//!
//! Colour range: a fixed `range`, or automatic. During a run the automatic range of a field
//! spans its lowest and highest value over every output time of the run (t = 0 included), the
//! same for every image of that field: images with an automatic range are drawn when the run
//! ends, from the values (and, for a moving body, positions) kept at their times (in a
//! temporary file, not in memory). `calor render` takes the frame's own range. Values outside
//! the range get the end colours; contour levels are drawn where the field crosses them
//! whatever the colour range.

pub mod camera;
pub mod cli;
pub mod colormap;
pub mod overlay;
pub mod pipeline;

use std::path::{Path, PathBuf};

use image::RgbaImage;

pub use crate::scene::images::{
    FieldName, ImageRequest, ImageTimes, RenderOptions, Slice, DEFAULT_SIZE, DEFAULT_UNIT,
};
pub use camera::{Camera, Rect, View};
pub use colormap::Colormap;
pub use overlay::Layout;
pub use pipeline::Renderer;

use crate::device::GpuContext;
use crate::error::{Error, Result};
use crate::scene::ValidScene;
use crate::setup::State;
use crate::snapshot::Snapshot;

/// Host-side particle data to draw; `spacing` 0 means unknown (estimated from neighbours).
#[derive(Clone, Copy, Debug)]
pub struct Particles<'a> {
    pub position: &'a [[f64; 3]],
    /// The field drawn (`RenderOptions::field`), one value per particle.
    pub value: &'a [f64],
    pub spacing: &'a [f64],
}

/// A rendered image with what a test needs to find things in it.
pub struct Image {
    pub pixels: RgbaImage,
    pub layout: Layout,
    pub camera: Camera,
    pub range: (f64, f64),
    /// Particles drawn (after the slice).
    pub drawn: usize,
}

/// A non-empty range: an empty or inverted one is widened around its value.
pub fn widen(lo: f64, hi: f64) -> (f64, f64) {
    let scale = lo.abs().max(hi.abs());
    if hi - lo > 1e-12 * scale && hi > lo {
        (lo, hi)
    } else {
        let mid = 0.5 * (lo + hi);
        let d = (0.05 * scale).max(0.5);
        (mid - d, mid + d)
    }
}

/// The finite values' min and max, widened when empty.
pub fn auto_range(values: &[f64]) -> (f64, f64) {
    let (lo, hi) = values
        .iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    if lo.is_finite() {
        widen(lo, hi)
    } else {
        (0.0, 1.0)
    }
}

/// Median distance to the nearest other particle over a sample, for frames without `dx`.
pub fn estimate_spacing(position: &[[f64; 3]]) -> f64 {
    let n = position.len();
    if n < 2 {
        return 1.0;
    }
    let stride = (n / 64).max(1);
    let mut nearest: Vec<f64> = (0..n)
        .step_by(stride)
        .map(|i| {
            let p = glam::DVec3::from(position[i]);
            position
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != i)
                .map(|(_, q)| p.distance_squared(glam::DVec3::from(*q)))
                .filter(|&d| d > 0.0)
                .fold(f64::INFINITY, f64::min)
        })
        .filter(|d| d.is_finite())
        .map(f64::sqrt)
        .collect();
    if nearest.is_empty() {
        return 1.0;
    }
    nearest.sort_by(f64::total_cmp);
    nearest[nearest.len() / 2]
}

/// Draw one frame. `range` is the colour range to use (already resolved by the caller).
pub fn render(
    ctx: &GpuContext,
    renderer: &Renderer,
    particles: Particles,
    time: Option<f64>,
    opts: &RenderOptions,
    range: (f64, f64),
) -> Result<Image> {
    let n = particles.position.len();
    if particles.value.len() != n || particles.spacing.len() != n {
        return Err(Error::Gpu(format!(
            "render: {n} positions but {} values and {} spacings",
            particles.value.len(),
            particles.spacing.len()
        )));
    }
    let range = widen(range.0, range.1);
    let fallback = if particles.spacing.iter().all(|&s| s > 0.0) {
        0.0
    } else {
        estimate_spacing(particles.position)
    };
    let spacing = |i: usize| {
        let s = particles.spacing[i];
        if s > 0.0 && s.is_finite() {
            s
        } else {
            fallback
        }
    };
    let selected: Vec<usize> = (0..n)
        .filter(|&i| match opts.slice {
            Some(s) => in_slice(&particles.position[i], spacing(i), s),
            None => true,
        })
        .collect();
    if selected.is_empty() {
        if let Some(sl) = opts.slice {
            let (lo, hi) = particles
                .position
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                    (a.min(p[sl.axis]), b.max(p[sl.axis]))
                });
            return Err(Error::Input {
                file: "--slice".into(),
                message: format!(
                    "the plane {}={} selects no particle (particle centres span {} = {lo} to {hi}; a particle is drawn within half a spacing of the plane)",
                    ["x", "y", "z"][sl.axis],
                    sl.at,
                    ["x", "y", "z"][sl.axis]
                ),
            });
        }
    }
    let max_radius = selected
        .iter()
        .map(|&i| 0.5 * spacing(i))
        .fold(0.0, f64::max);
    let framed: Vec<[f64; 3]> = if selected.is_empty() {
        particles.position.to_vec()
    } else {
        selected.iter().map(|&i| particles.position[i]).collect()
    };
    let (lo, hi) = camera::bounds(&framed, max_radius.max(0.5 * fallback));
    let [width, height] = opts.size;
    let layout = Layout::new(width, height);
    let cam = Camera::fit(&opts.view, lo, hi, layout.plot).ok_or_else(|| Error::Input {
        file: "image view".into(),
        message: "the camera's eye lies on its target, or `up` is along the line of sight".into(),
    })?;
    // Not clamped: the colour lookup clamps, and the isotherm test must see the true field
    // (clamping made every level beyond the range land on the same line).
    let norm = |t: f64| -> f32 {
        let u = (t - range.0) / (range.1 - range.0);
        if u.is_finite() {
            u as f32
        } else {
            0.0
        }
    };
    let instances: Vec<pipeline::Instance> = selected
        .iter()
        .map(|&i| {
            let p = glam::DVec3::from(particles.position[i]) - cam.origin;
            pipeline::Instance {
                position: [p.x as f32, p.y as f32, p.z as f32],
                radius: (0.5 * spacing(i)) as f32,
                value: norm(particles.value[i]),
            }
        })
        .collect();
    let levels: Vec<f32> = opts.contours.iter().map(|&l| norm(l)).collect();
    let right = cam.right();
    let up = cam.up();
    let input = pipeline::DrawInput {
        size: opts.size,
        viewport: layout.plot,
        background: overlay::BACKGROUND,
        instances: &instances,
        camera: pipeline::CameraUniform {
            view_proj: cam.view_proj(),
            right: [right.x as f32, right.y as f32, right.z as f32, 0.0],
            up: [up.x as f32, up.y as f32, up.z as f32, 0.0],
            params: [
                cam.depth_per_unit() as f32,
                pipeline::FIELD_RADIUS_SCALE,
                // Looking along a lattice axis the gaps go straight through the body.
                if opts.slice.is_some() || matches!(opts.view, View::X | View::Y | View::Z) {
                    1.0
                } else {
                    0.0
                },
                0.0,
            ],
        },
        lut: pipeline::LutUniform::new(opts.colormap),
        contours: pipeline::ContourUniform::new(&levels, overlay::INK),
    };
    let raw = renderer.draw(ctx, &input)?;
    let mut pixels = RgbaImage::from_raw(width, height, raw)
        .ok_or_else(|| Error::Gpu("render: read-back has the wrong size".into()))?;
    let caption = format!("{} [{}]", opts.field.caption(), opts.unit);
    let time = match time {
        Some(t) => format!("t = {}", overlay::format_time(t)),
        None => "t = ?".into(),
    };
    overlay::draw(
        &mut pixels,
        &layout,
        opts.colormap,
        &overlay::Labels {
            caption: &caption,
            time: &time,
            range,
            contours: &opts.contours,
        },
    );
    Ok(Image {
        pixels,
        layout,
        camera: cam,
        range,
        drawn: selected.len(),
    })
}

/// PNG bytes (RGB, 8 bits) of an image.
pub fn encode_png(img: &RgbaImage) -> Result<Vec<u8>> {
    use image::ImageEncoder;
    let rgb: Vec<u8> = img.pixels().flat_map(|p| [p[0], p[1], p[2]]).collect();
    let mut out = Vec::new();
    image::codecs::png::PngEncoder::new(&mut out)
        .write_image(
            &rgb,
            img.width(),
            img.height(),
            image::ExtendedColorType::Rgb8,
        )
        .map_err(|e| Error::Gpu(format!("render: cannot encode PNG: {e}")))?;
    Ok(out)
}

/// Write an image as PNG, atomically.
pub fn write_png(path: &Path, img: &RgbaImage) -> Result<()> {
    let bytes = encode_png(img)?;
    crate::output::write_atomic(path, |w| w.write_all(&bytes))
}

/// The fix when no adapter can draw.
pub const VULKAN_HELP: &str = "install a Vulkan driver (on Debian/Ubuntu: \
     `apt-get install mesa-vulkan-drivers` for Mesa's lavapipe, which runs on the CPU)";

/// What a run tells the user when images cannot be drawn, naming the fix.
pub fn skipped_warning(e: &Error) -> String {
    format!(
        "images skipped: {e}. To get them, {VULKAN_HELP}, then rerun, or draw the saved \
         state with `calor render <out>/final.csv`"
    )
}

/// Whether particle `i` lies within half a spacing of a slice plane.
fn in_slice(position: &[f64; 3], spacing: f64, s: Slice) -> bool {
    (position[s.axis] - s.at).abs() <= 0.5 * spacing * (1.0 + 1e-9)
}

/// Every `[[output.images]]` slice must select a particle, as every selector must: checked
/// before a run writes anything (exit code 2).
pub fn check_slices(scene: &ValidScene, state: &State) -> Result<()> {
    for (k, req) in scene.images.iter().enumerate() {
        let Some(sl) = req.options.slice else {
            continue;
        };
        let n = state.len();
        if !(0..n).any(|i| in_slice(&state.position[i], state.spacing[i], sl)) {
            let axis = ["x", "y", "z"][sl.axis];
            let (lo, hi) = state
                .position
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                    (a.min(p[sl.axis]), b.max(p[sl.axis]))
                });
            return Err(Error::scene(
                &scene.file,
                format!("output.images.{k}.slice.at"),
                format!(
                    "the plane {axis} = {} selects no particle: particle centres span {axis} = {lo} to {hi}, and a slice draws those within half a spacing of it",
                    sl.at
                ),
            ));
        }
    }
    Ok(())
}

/// Lowest and highest finite value seen, over any number of fields.
#[derive(Clone, Copy, Debug)]
pub struct Extremes {
    pub lo: f64,
    pub hi: f64,
}

impl Default for Extremes {
    fn default() -> Self {
        Extremes {
            lo: f64::INFINITY,
            hi: f64::NEG_INFINITY,
        }
    }
}

impl Extremes {
    pub fn add(&mut self, values: &[f64]) {
        for &v in values.iter().filter(|v| v.is_finite()) {
            self.lo = self.lo.min(v);
            self.hi = self.hi.max(v);
        }
    }
    /// The colour range: these extremes, widened when empty; 0..1 when nothing was seen.
    pub fn range(&self) -> (f64, f64) {
        if self.lo.is_finite() {
            widen(self.lo, self.hi)
        } else {
            (0.0, 1.0)
        }
    }
}

/// Fields kept for the images drawn at the end of the run, in an anonymous temporary file (a
/// long run with `times = "all"` would not fit in memory). Each kept frame is one record of
/// `record` f64: the positions (3 per particle) when the body moves, then each automatic
/// field's values.
struct Spool {
    file: std::fs::File,
    frames: Vec<(f64, Vec<usize>)>,
    record: usize,
}

impl Spool {
    fn new(record: usize) -> Result<Spool> {
        let file = tempfile::tempfile().map_err(|source| Error::Io {
            path: std::env::temp_dir(),
            source,
        })?;
        Ok(Spool {
            file,
            frames: Vec::new(),
            record,
        })
    }

    fn io(e: std::io::Error) -> Error {
        Error::Io {
            path: std::env::temp_dir(),
            source: e,
        }
    }

    fn push(&mut self, t: f64, requests: Vec<usize>, values: &[f64]) -> Result<()> {
        use std::io::{Seek, SeekFrom, Write};
        let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        self.file.seek(SeekFrom::End(0)).map_err(Self::io)?;
        self.file.write_all(&bytes).map_err(Self::io)?;
        self.frames.push((t, requests));
        Ok(())
    }

    fn read(&mut self, k: usize) -> Result<Vec<f64>> {
        use std::io::{Read, Seek, SeekFrom};
        let mut bytes = vec![0u8; 8 * self.record];
        self.file
            .seek(SeekFrom::Start((k * 8 * self.record) as u64))
            .map_err(Self::io)?;
        self.file.read_exact(&mut bytes).map_err(Self::io)?;
        Ok(bytes
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8])))
            .collect())
    }
}

/// The images a run writes: the driver hands it the snapshot at t = 0 and at every output
/// time, then calls `finish`. Each image draws the particles where the snapshot has them,
/// coloured by its request's field. Without a usable adapter the images are skipped with a
/// warning and the run goes on.
pub struct RunImages<'a> {
    state: &'a State,
    requests: &'a [ImageRequest],
    gpu: Option<(GpuContext, Renderer)>,
    written: Vec<usize>,
    dir: PathBuf,
    end_time: f64,
    warnings: Vec<String>,
    /// The fields drawn with an automatic range, each with its extremes over every output
    /// time so far (the automatic range is per field).
    auto: Vec<(FieldName, Extremes)>,
    /// The particles move: kept frames hold their positions too.
    moves: bool,
    /// Frames of the images with an automatic range, drawn by `finish`.
    spool: Option<Spool>,
}

impl<'a> RunImages<'a> {
    /// `moves`: the scene's particles move (its snapshots carry motion fields).
    pub fn new(
        scene: &'a ValidScene,
        state: &'a State,
        moves: bool,
        out_dir: &Path,
    ) -> Result<RunImages<'a>> {
        let requests = &scene.images[..];
        let mut warnings = Vec::new();
        let dir = out_dir.join("images");
        let gpu = if requests.is_empty() {
            None
        } else {
            crate::output::create_dir(&dir)?;
            match GpuContext::new(None).and_then(|ctx| Renderer::new(&ctx).map(|r| (ctx, r))) {
                Ok(g) => Some(g),
                Err(e) => {
                    warnings.push(skipped_warning(&e));
                    None
                }
            }
        };
        let mut auto: Vec<(FieldName, Extremes)> = Vec::new();
        for r in requests.iter().filter(|r| r.options.range.is_none()) {
            if !auto.iter().any(|(f, _)| *f == r.options.field) {
                auto.push((r.options.field, Extremes::default()));
            }
        }
        Ok(RunImages {
            state,
            requests,
            gpu,
            written: vec![0; requests.len()],
            dir,
            end_time: scene.end_time,
            warnings,
            auto,
            moves,
            spool: None,
        })
    }

    fn due(&self, times: &ImageTimes, t: f64) -> bool {
        let tol = self.end_time * 1e-9;
        match times {
            ImageTimes::End => (t - self.end_time).abs() <= tol,
            ImageTimes::All => true,
            ImageTimes::At(v) => v.iter().any(|&ti| (ti - t).abs() <= tol),
        }
    }

    fn draw(
        &mut self,
        k: usize,
        t: f64,
        position: &[[f64; 3]],
        value: &[f64],
        range: (f64, f64),
    ) -> Result<()> {
        let Some((ctx, renderer)) = &self.gpu else {
            return Ok(());
        };
        let req = &self.requests[k];
        let particles = Particles {
            position,
            value,
            spacing: &self.state.spacing,
        };
        match render(ctx, renderer, particles, Some(t), &req.options, range) {
            Ok(img) => {
                let path = self
                    .dir
                    .join(format!("{}_{:05}.png", req.name, self.written[k]));
                write_png(&path, &img.pixels)?;
                self.written[k] += 1;
            }
            Err(e) => {
                self.warnings.push(skipped_warning(&e));
                self.gpu = None;
            }
        }
        Ok(())
    }

    /// The values request `k` draws from a snapshot (its field; a motion field of a body at
    /// rest, which validation refuses, draws zeros).
    fn values<'s>(&self, k: usize, snap: &'s Snapshot) -> std::borrow::Cow<'s, [f64]> {
        snap.scalar(self.requests[k].options.field)
            .unwrap_or_else(|| std::borrow::Cow::Owned(vec![0.0; snap.len()]))
    }

    /// The snapshot at an output time (or t = 0): images with a fixed range are drawn now,
    /// those with an automatic one are kept for `finish`.
    pub fn frame(&mut self, t: f64, snap: &Snapshot) -> Result<()> {
        let due: Vec<bool> = self
            .requests
            .iter()
            .map(|r| self.due(&r.times, t))
            .collect();
        self.images_of(t, snap, |k| due[k])
    }

    /// Draw (fixed range) or keep (automatic range) the requests `wanted` picks among those
    /// due at `t`, after adding the snapshot to every automatic field's extremes.
    fn images_of(&mut self, t: f64, snap: &Snapshot, wanted: impl Fn(usize) -> bool) -> Result<()> {
        for (f, ex) in &mut self.auto {
            if let Some(v) = snap.scalar(*f) {
                ex.add(&v);
            }
        }
        if self.gpu.is_none() {
            return Ok(());
        }
        let mut later = Vec::new();
        for k in 0..self.requests.len() {
            if !wanted(k) {
                continue;
            }
            match self.requests[k].options.range {
                Some(range) => {
                    let v = self.values(k, snap);
                    self.draw(k, t, &snap.position, &v, range)?
                }
                None => later.push(k),
            }
        }
        if !later.is_empty() {
            let mut record = Vec::with_capacity(self.record_len());
            if self.moves {
                record.extend(snap.position.iter().flatten());
            }
            for (f, _) in &self.auto {
                match snap.scalar(*f) {
                    Some(v) => record.extend_from_slice(&v),
                    None => record.extend(std::iter::repeat_n(0.0, snap.len())),
                }
            }
            if self.spool.is_none() {
                self.spool = Some(Spool::new(self.record_len())?);
            }
            if let Some(sp) = &mut self.spool {
                sp.push(t, later, &record)?;
            }
        }
        Ok(())
    }

    /// f64 per kept frame: positions when moving, then one value per particle per
    /// automatic field.
    fn record_len(&self) -> usize {
        let n = self.state.len();
        (if self.moves { 3 * n } else { 0 }) + self.auto.len() * n
    }

    /// Draw the kept frames with the run's automatic ranges; the warnings for
    /// `summary.json` (images skipped, and why).
    pub fn finish(mut self) -> Result<Vec<String>> {
        let n = self.state.len();
        if let Some(mut sp) = self.spool.take() {
            for f in 0..sp.frames.len() {
                let record = sp.read(f)?;
                let (t, ks) = sp.frames[f].clone();
                let (position, fields) = if self.moves {
                    let (p, rest) = record.split_at(3 * n);
                    let p: Vec<[f64; 3]> = p.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
                    (std::borrow::Cow::Owned(p), rest)
                } else {
                    (
                        std::borrow::Cow::Borrowed(&self.state.position[..]),
                        &record[..],
                    )
                };
                for k in ks {
                    let field = self.requests[k].options.field;
                    let Some(a) = self.auto.iter().position(|(f, _)| *f == field) else {
                        continue;
                    };
                    let range = self.auto[a].1.range();
                    self.draw(k, t, &position, &fields[a * n..(a + 1) * n], range)?;
                }
            }
        }
        Ok(self.warnings)
    }

    /// The images of a run stopped at time `t` (a signal): every request not drawn at `t`
    /// already gets a frame of the time reached (`framed`: `frame(t, ..)` was called).
    pub fn stopped(&mut self, t: f64, snap: &Snapshot, framed: bool) -> Result<()> {
        let due: Vec<bool> = self
            .requests
            .iter()
            .map(|r| self.due(&r.times, t))
            .collect();
        self.images_of(t, snap, |k| !(framed && due[k]))
    }

    /// How far the images have got, for a checkpoint: images drawn per request, the run's
    /// extremes so far and the kept frames with their records.
    pub fn progress(&mut self) -> Result<ImagesProgress> {
        let mut kept = Vec::new();
        let mut values = Vec::new();
        if let Some(sp) = &mut self.spool {
            for f in 0..sp.frames.len() {
                values.extend(sp.read(f)?);
                kept.push(sp.frames[f].clone());
            }
        }
        Ok(ImagesProgress {
            written: self.written.clone(),
            extremes: self.auto.iter().map(|(_, e)| (e.lo, e.hi)).collect(),
            kept,
            values,
        })
    }

    /// Continue where a checkpoint's [`RunImages::progress`] was: numbering, automatic ranges
    /// and the frames still to draw. A checkpoint of other requests or particles is refused.
    pub fn restore(&mut self, p: &ImagesProgress) -> Result<()> {
        let record = self.record_len();
        let bad = |message: String| Error::Input {
            file: crate::checkpoint::FILE.into(),
            message,
        };
        if p.written.len() != self.written.len() || p.extremes.len() != self.auto.len() {
            return Err(bad(format!(
                "the checkpoint has {} image request(s), the scene {}",
                p.written.len(),
                self.written.len()
            )));
        }
        if p.values.len() != p.kept.len() * record
            || p.kept
                .iter()
                .flat_map(|f| &f.1)
                .any(|&k| k >= p.written.len())
        {
            return Err(bad(
                "the checkpoint's kept image frames do not fit the scene".into(),
            ));
        }
        self.written = p.written.clone();
        for ((_, e), &(lo, hi)) in self.auto.iter_mut().zip(&p.extremes) {
            *e = Extremes { lo, hi };
        }
        self.spool = None;
        if !p.kept.is_empty() {
            let mut sp = Spool::new(record)?;
            for (f, (t, ks)) in p.kept.iter().enumerate() {
                sp.push(*t, ks.clone(), &p.values[f * record..(f + 1) * record])?;
            }
            self.spool = Some(sp);
        }
        Ok(())
    }
}

/// What [`RunImages`] has accumulated, as a checkpoint keeps it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ImagesProgress {
    pub written: Vec<usize>,
    /// Per automatically ranged field (in the order of the requests that first use it), its
    /// extremes so far (`Extremes`), `(lo, hi)`.
    pub extremes: Vec<(f64, f64)>,
    /// Frames kept for the automatic range: time and the requests due.
    pub kept: Vec<(f64, Vec<usize>)>,
    /// Their records (`Spool`), one after the other.
    pub values: Vec<f64>,
}
