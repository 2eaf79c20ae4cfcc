//! Probe time histories: `probes.csv` (`time,<probe>...`) and `probes.png` (each probe's
//! temperature against time, with the scene's closed form dashed where it has one), what the
//! paper's figures 4 and 5 (docs/physics.md) show. Probes are read at t = 0, at every output time and, with
//! `output.probes_every`, at the end of the first step at or after each multiple of it (the
//! `time` column is that step's exact time), without forcing frames or images.

use std::path::Path;

use crate::error::Result;
use crate::output::csv;
use crate::reference::Reference;
use crate::scene::ValidScene;
use crate::setup::Setup;

pub struct ProbeLog {
    names: Vec<String>,
    particles: Vec<usize>,
    pub rows: Vec<(f64, Vec<f64>)>,
    every: Option<f64>,
    /// Index of the next `every` sample time.
    next: u64,
    end_time: f64,
}

impl ProbeLog {
    pub fn new(scene: &ValidScene, setup: &Setup) -> ProbeLog {
        ProbeLog {
            names: scene.probes.iter().map(|p| p.name.clone()).collect(),
            particles: setup.probe_particles.clone(),
            rows: Vec::new(),
            every: scene.probes_every.filter(|_| !scene.probes.is_empty()),
            next: 1,
            end_time: scene.end_time,
        }
    }

    fn next_time(&self) -> Option<f64> {
        self.every.map(|e| self.next as f64 * e)
    }

    /// Steps of size `h` from time `t` until the next sample is due (at least 1); `None`
    /// without `probes_every`.
    pub fn steps_to_next(&self, t: f64, h: f64) -> Option<u64> {
        let tn = self.next_time()?;
        let m = ((tn - t) / h - 1e-9).ceil();
        Some(if m >= 1.0 { m as u64 } else { 1 })
    }

    /// Whether a `probes_every` sample is due at time `t`.
    pub fn due(&self, t: f64) -> bool {
        self.next_time()
            .is_some_and(|tn| t >= tn - 1e-9 * self.end_time && tn <= self.end_time)
    }

    /// Record the probes at time `t` (once per time).
    pub fn sample(&mut self, t: f64, temperature: &[f64]) {
        if let Some(e) = self.every {
            while (self.next as f64) * e <= t + 1e-9 * self.end_time {
                self.next += 1;
            }
        }
        if self
            .rows
            .last()
            .is_some_and(|(t0, _)| (t - t0).abs() <= 1e-12 * self.end_time)
        {
            return;
        }
        let row = self.particles.iter().map(|&i| temperature[i]).collect();
        self.rows.push((t, row));
    }

    /// The rows so far and the index of the next `probes_every` sample (a checkpoint).
    pub fn progress(&self) -> (Vec<(f64, Vec<f64>)>, u64) {
        (self.rows.clone(), self.next)
    }

    /// Continue from a checkpoint's [`ProbeLog::progress`]; rows of another probe count are
    /// refused.
    pub fn restore(&mut self, rows: &[(f64, Vec<f64>)], next: u64) -> Result<()> {
        if rows.iter().any(|r| r.1.len() != self.particles.len()) || next == 0 {
            return Err(crate::error::Error::Input {
                file: crate::checkpoint::FILE.into(),
                message: format!(
                    "the checkpoint's probe rows do not fit the scene's {} probe(s)",
                    self.particles.len()
                ),
            });
        }
        self.rows = rows.to_vec();
        self.next = next;
        Ok(())
    }

    pub fn write_csv(&self, path: &Path) -> Result<()> {
        csv::write_probes(path, &self.names, &self.rows)
    }

    /// `probes.png`; nothing without probes.
    pub fn write_png(&self, path: &Path, scene: &ValidScene, setup: &Setup) -> Result<()> {
        if self.names.is_empty() || self.rows.is_empty() {
            return Ok(());
        }
        let reference = Reference::of(scene, setup).ok().flatten();
        let mut lines = Vec::new();
        for (k, name) in self.names.iter().enumerate() {
            let colour = crate::plot::PALETTE[k % crate::plot::PALETTE.len()];
            let i = self.particles[k];
            let at = setup.state.position[i];
            lines.push(crate::plot::Line {
                label: format!("{name} ({:.3}, {:.3}, {:.3})", at[0], at[1], at[2]),
                points: self.rows.iter().map(|(t, v)| (*t, v[k])).collect(),
                colour,
                dashed: false,
            });
            if let Some(r) = &reference {
                let t_last = self.rows.last().map_or(0.0, |r| r.0);
                // The closed form on a fine grid of its own, not only at the samples.
                let pts = (0..=200)
                    .map(|j| {
                        let t = t_last * j as f64 / 200.0;
                        (t, r.at(at, t))
                    })
                    .collect();
                lines.push(crate::plot::Line {
                    label: format!("{name}: closed form"),
                    points: pts,
                    colour,
                    dashed: true,
                });
            }
        }
        let title = format!("{}: probe temperatures", scene.name);
        let img = crate::plot::lines(&title, "time", "temperature", &lines, (900, 540))?;
        crate::render::write_png(path, &img)
    }
}
