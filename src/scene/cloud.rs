//! Particle lists (`[[particles]]`): arbitrary particle positions with a volume each, read
//! from a CSV file, as an LS-DYNA deck's `*NODE` + `*ELEMENT_SPH` give them. A particle's
//! spacing is `s = V^(1/3)` (the edge of a cube of its volume; on a lattice exactly `dx`), its
//! smoothing length `h = h_over_spacing * s`, its share of a surface `s^2`
//! (`docs/scenes.md`, "Particle lists").

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::error::{Error, Result};

/// One `[[particles]]` entry exactly as written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParticlesSpec {
    pub name: Option<String>,
    /// CSV file, relative to the scene file's folder.
    pub file: String,
    /// Take only the rows whose `part` column equals this.
    pub part: Option<i64>,
    pub material: String,
    /// Initial temperature of rows whose `temperature` cell is empty (or absent).
    #[serde(default)]
    pub temperature: f64,
    /// `h / V^(1/3)` (LS-DYNA's CSLH); default `sph.h_over_dx`.
    pub h_over_spacing: Option<f64>,
}

/// One row of a particle CSV.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    pub id: u64,
    pub position: [f64; 3],
    pub volume: f64,
    pub part: Option<i64>,
    pub temperature: Option<f64>,
    /// 1-based line in the file, for messages.
    pub line: usize,
}

/// A particle CSV: header `id,x,y,z,volume,part,temperature` (`id`, `part` and
/// `temperature` optional).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ParticleTable {
    pub rows: Vec<Row>,
}

pub const CSV_HEADER: &str = "id,x,y,z,volume,part,temperature";

impl ParticleTable {
    /// Parse CSV text; `label` names the file in messages.
    pub fn parse(text: &str, label: &str) -> Result<ParticleTable> {
        let bad = |line: usize, message: String| Error::Input {
            file: format!("{label}:{line}"),
            message,
        };
        let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));
        let (_, header) = lines
            .find(|(_, l)| !l.trim().is_empty())
            .ok_or_else(|| bad(1, format!("empty file: expected the header {CSV_HEADER}")))?;
        let header: Vec<&str> = header.split(',').map(str::trim).collect();
        let col = |name: &str| header.iter().position(|h| *h == name);
        for h in &header {
            if !CSV_HEADER.split(',').any(|k| k == *h) {
                return Err(bad(
                    1,
                    format!("unknown column \"{h}\" (columns: {CSV_HEADER}; x, y, z and volume required)"),
                ));
            }
        }
        let (Some(x), Some(y), Some(z), Some(v)) = (col("x"), col("y"), col("z"), col("volume"))
        else {
            return Err(bad(
                1,
                format!("the header needs the columns x, y, z and volume (columns: {CSV_HEADER})"),
            ));
        };
        let (id, part, temp) = (col("id"), col("part"), col("temperature"));
        let mut rows = Vec::new();
        for (line, text) in lines {
            if text.trim().is_empty() {
                continue;
            }
            let cells: Vec<&str> = text.split(',').map(str::trim).collect();
            if cells.len() != header.len() {
                return Err(bad(
                    line,
                    format!("{} cells, the header has {}", cells.len(), header.len()),
                ));
            }
            let real = |c: usize, allowed: &str| -> Result<f64> {
                match cells[c].parse::<f64>() {
                    Ok(v) if v.is_finite() => Ok(v),
                    _ => Err(bad(
                        line,
                        format!("column {}: {allowed}, got \"{}\"", header[c], cells[c]),
                    )),
                }
            };
            let position = [
                real(x, "a finite number")?,
                real(y, "a finite number")?,
                real(z, "a finite number")?,
            ];
            let volume = real(v, "a finite number > 0")?;
            if volume <= 0.0 {
                return Err(bad(
                    line,
                    format!("column volume: must be > 0, got {volume}"),
                ));
            }
            let id = match id {
                Some(c) => cells[c].parse::<u64>().map_err(|_| {
                    bad(
                        line,
                        format!("column id: an integer >= 0, got \"{}\"", cells[c]),
                    )
                })?,
                None => rows.len() as u64 + 1,
            };
            let part = match part {
                Some(c) if !cells[c].is_empty() => Some(cells[c].parse::<i64>().map_err(|_| {
                    bad(
                        line,
                        format!("column part: an integer, got \"{}\"", cells[c]),
                    )
                })?),
                _ => None,
            };
            let temperature = match temp {
                Some(c) if !cells[c].is_empty() => Some(real(c, "a finite number or empty")?),
                _ => None,
            };
            rows.push(Row {
                id,
                position,
                volume,
                part,
                temperature,
                line,
            });
        }
        Ok(ParticleTable { rows })
    }

    /// The CSV text (shortest round-trip number formatting: reading it back gives the same
    /// values bit for bit).
    pub fn to_csv(&self) -> String {
        let mut s = String::with_capacity(64 * self.rows.len() + 64);
        s.push_str(CSV_HEADER);
        s.push('\n');
        for r in &self.rows {
            let part = r.part.map(|p| p.to_string()).unwrap_or_default();
            let t = r.temperature.map(|t| format!("{t:?}")).unwrap_or_default();
            s.push_str(&format!(
                "{},{:?},{:?},{:?},{:?},{part},{t}\n",
                r.id, r.position[0], r.position[1], r.position[2], r.volume
            ));
        }
        s
    }
}

/// Where `[[particles]]` files come from: the scene's folder, or tables a deck reader holds
/// in memory under the names its scene references.
#[derive(Clone, Debug, Default)]
pub struct ParticleFiles {
    pub dir: Option<PathBuf>,
    pub memory: BTreeMap<String, ParticleTable>,
}

impl ParticleFiles {
    /// Files relative to the folder of the scene file `label` (a path, or `builtin:NAME`).
    pub fn beside(label: &str) -> ParticleFiles {
        let dir = if label.starts_with("builtin:") {
            None
        } else {
            Path::new(label).parent().map(Path::to_path_buf)
        };
        ParticleFiles {
            dir,
            memory: BTreeMap::new(),
        }
    }

    fn load(&self, name: &str, key: &str, scene_file: &str) -> Result<(String, ParticleTable)> {
        if let Some(t) = self.memory.get(name) {
            return Ok((name.to_string(), t.clone()));
        }
        let path = match &self.dir {
            Some(d) => d.join(name),
            None => PathBuf::from(name),
        };
        let label = path.display().to_string();
        let text = std::fs::read_to_string(&path).map_err(|e| {
            Error::scene(
                scene_file,
                key,
                format!("cannot read the particle file {label}: {e}"),
            )
        })?;
        Ok((label.clone(), ParticleTable::parse(&text, &label)?))
    }
}

/// A checked particle list.
#[derive(Clone, Debug)]
pub struct Cloud {
    pub name: String,
    pub material: usize,
    /// The file the particles came from, for messages.
    pub file: String,
    /// Node ids (`*NODE` NID), unique across the scene's particle lists.
    pub id: Vec<u64>,
    pub position: Vec<[f64; 3]>,
    pub volume: Vec<f64>,
    pub temperature: Vec<f64>,
    pub h_over_spacing: f64,
}

impl Cloud {
    pub fn particles(&self) -> usize {
        self.position.len()
    }
    /// `s = V^(1/3)`: the particle's spacing.
    pub fn spacing(&self, i: usize) -> f64 {
        self.volume[i].cbrt()
    }
}

/// Check `[[particles]]`: files readable, materials known, every row of a file taken by
/// exactly one entry, node ids unique. `materials` maps names to indices.
pub fn validate(
    specs: &[ParticlesSpec],
    scene_file: &str,
    files: &ParticleFiles,
    materials: &BTreeMap<String, usize>,
    default_h_over_spacing: f64,
) -> Result<Vec<Cloud>> {
    let err = |key: String, message: String| Error::scene(scene_file, key, message);
    let mut tables: BTreeMap<&str, (String, ParticleTable, Vec<bool>)> = BTreeMap::new();
    let mut clouds = Vec::new();
    let mut names = BTreeMap::new();
    let mut ids: HashMap<u64, String> = HashMap::new();
    for (i, s) in specs.iter().enumerate() {
        let base = format!("particles.{i}");
        let name = s.name.clone().unwrap_or_else(|| format!("particles{i}"));
        if names.insert(name.clone(), i).is_some() {
            return Err(err(
                format!("{base}.name"),
                format!("particle list name \"{name}\" is used twice"),
            ));
        }
        let material = *materials.get(&s.material).ok_or_else(|| {
            err(
                format!("{base}.material"),
                format!(
                    "no material named \"{}\" (materials: {})",
                    s.material,
                    materials.keys().cloned().collect::<Vec<_>>().join(", ")
                ),
            )
        })?;
        if !s.temperature.is_finite() {
            return Err(err(
                format!("{base}.temperature"),
                format!("must be a finite number, got {}", s.temperature),
            ));
        }
        let h = s.h_over_spacing.unwrap_or(default_h_over_spacing);
        if !(1.0..=3.0).contains(&h) {
            return Err(err(
                format!("{base}.h_over_spacing"),
                format!("must be in [1, 3], got {h}"),
            ));
        }
        if !tables.contains_key(s.file.as_str()) {
            let (label, t) = files.load(&s.file, &format!("{base}.file"), scene_file)?;
            let n = t.rows.len();
            tables.insert(&s.file, (label, t, vec![false; n]));
        }
        let (label, table, taken) = tables.get_mut(s.file.as_str()).expect("inserted above");
        let mut c = Cloud {
            name,
            material,
            file: label.clone(),
            id: Vec::new(),
            position: Vec::new(),
            volume: Vec::new(),
            temperature: Vec::new(),
            h_over_spacing: h,
        };
        for (r, row) in table.rows.iter().enumerate() {
            if s.part.is_some() && row.part != s.part {
                continue;
            }
            if taken[r] {
                return Err(Error::Input {
                    file: format!("{label}:{}", row.line),
                    message: format!(
                        "this particle is taken by two [[particles]] entries ({base} is the second)"
                    ),
                });
            }
            taken[r] = true;
            if let Some(prev) = ids.insert(row.id, format!("{label}:{}", row.line)) {
                return Err(Error::Input {
                    file: format!("{label}:{}", row.line),
                    message: format!("node id {} is used twice (first at {prev})", row.id),
                });
            }
            c.id.push(row.id);
            c.position.push(row.position);
            c.volume.push(row.volume);
            c.temperature.push(row.temperature.unwrap_or(s.temperature));
        }
        if c.position.is_empty() {
            return Err(err(
                format!("{base}.part"),
                format!(
                    "{label} has no row{}",
                    s.part
                        .map(|p| format!(" with part = {p}"))
                        .unwrap_or_default()
                ),
            ));
        }
        clouds.push(c);
    }
    for (label, table, taken) in tables.values() {
        if let Some(r) = taken.iter().position(|t| !t) {
            let row = &table.rows[r];
            return Err(Error::Input {
                file: format!("{label}:{}", row.line),
                message: format!(
                    "no [[particles]] entry takes this row (part {}): give an entry with `part = {}`",
                    row.part.map(|p| p.to_string()).unwrap_or("empty".into()),
                    row.part.map(|p| p.to_string()).unwrap_or("N".into()),
                ),
            });
        }
    }
    Ok(clouds)
}
