//! ParaView output: `frames/NNNNN.vtu` (VTK XML unstructured grid of vertices, binary
//! base64 data) and `frames.pvd` listing them with their times.
//!
//! Point data per particle: `temperature`, `material`, `id` (scene order, as in
//! `final.csv`), `spacing` (the lattice dx: ParaView's Point Gaussian scale is half of it),
//! `volume` (`m / rho`), `held` (1 where a temperature or load-curve condition prescribes
//! T), `conditions` (bit k set when boundary condition k, k < 31, acts on the particle) and
//! `heat_rate` (`m c (T(t_k) - T(t_k-1)) / (t_k - t_k-1)`: the mean power the particle
//! gained over the interval ending at this frame, conduction and conditions together; 0 in
//! the first frame). Summed over particles it is the body's energy change per time.
//!
//! Points are where the snapshot has the particles (deformed positions). A scene whose
//! particles move adds `velocity` and `displacement` (`x - x0`, 3-component arrays),
//! `density`, `pressure` (positive in compression) and `von_mises`, and its `volume` is the
//! current `m / rho`; a scene with a plastic material then adds `plastic_strain` (effective)
//! and `plastic_strain_rate` (over the last step).

use std::path::{Path, PathBuf};

use base64::Engine;

use super::write_atomic;
use crate::error::{Error, Result};
use crate::scene::ValidScene;
use crate::setup::Setup;
use crate::snapshot::Snapshot;

fn b64_block(bytes: &[u8]) -> String {
    // VTK binary inline: a UInt64 byte count, then the data, base64 encoded together.
    let mut buf = Vec::with_capacity(8 + bytes.len());
    buf.extend_from_slice(&(bytes.len() as u64).to_le_bytes());
    buf.extend_from_slice(bytes);
    base64::engine::general_purpose::STANDARD.encode(buf)
}

/// A point-data array of a frame: name, VTK type, little-endian bytes.
pub struct Field {
    pub name: &'static str,
    pub vtk_type: &'static str,
    /// 1 for a scalar, 3 for a vector.
    pub components: u32,
    pub bytes: Vec<u8>,
}

fn field<T: Copy>(
    name: &'static str,
    vtk_type: &'static str,
    v: &[T],
    to: fn(T) -> Vec<u8>,
) -> Field {
    Field {
        name,
        vtk_type,
        components: 1,
        bytes: v.iter().flat_map(|&x| to(x)).collect(),
    }
}

fn f64_field(name: &'static str, v: &[f64]) -> Field {
    field(name, "Float64", v, |x| x.to_le_bytes().to_vec())
}

fn vector_field(name: &'static str, v: &[[f64; 3]]) -> Field {
    Field {
        name,
        vtk_type: "Float64",
        components: 3,
        bytes: v.iter().flatten().flat_map(|x| x.to_le_bytes()).collect(),
    }
}

/// A frame's time and temperatures.
pub type Frame = (f64, Vec<f64>);

/// The `.vtu` frames of one run and their `frames.pvd`: the per-particle data that does not
/// change is computed once.
pub struct Series {
    dir: PathBuf,
    pvd: PathBuf,
    frames: Vec<(f64, String)>,
    /// `m c` per particle, for the heat rate.
    heat_capacity: Vec<f64>,
    mass: Vec<f64>,
    /// Arrays that never change: `material`, `id`, `spacing` (before `volume`), then `held`,
    /// `conditions` (after it).
    fixed: Vec<Field>,
    /// `m / rho` of the setup: the volume of a body at rest.
    volume: Field,
    previous: Option<(f64, Vec<f64>)>,
}

impl Series {
    /// Frames go to `out_dir/frames/`, the collection to `out_dir/frames.pvd`.
    pub fn new(scene: &ValidScene, setup: &Setup, out_dir: &Path) -> Result<Series> {
        let st = &setup.state;
        let n = st.len();
        let mut held = vec![0u8; n];
        let mut conditions = vec![0i32; n];
        for (k, (bc, set)) in scene.boundaries.iter().zip(&setup.sets).enumerate() {
            for &i in &set.indices {
                if bc.kind.is_prescribed() {
                    held[i as usize] = 1;
                }
                if k < 31 {
                    conditions[i as usize] |= 1 << k;
                }
            }
        }
        let ids: Vec<i64> = (0..n as i64).collect();
        let volume: Vec<f64> = (0..n).map(|i| st.volume(i)).collect();
        let heat_capacity = (0..n)
            .map(|i| st.mass[i] * setup.materials[st.material[i] as usize].specific_heat)
            .collect();
        let fixed = vec![
            field("material", "Int32", &st.material, |m| {
                (m as i32).to_le_bytes().to_vec()
            }),
            field("id", "Int64", &ids, |v| v.to_le_bytes().to_vec()),
            field("spacing", "Float64", &st.spacing, |v| {
                v.to_le_bytes().to_vec()
            }),
            field("held", "UInt8", &held, |v| vec![v]),
            field("conditions", "Int32", &conditions, |v| {
                v.to_le_bytes().to_vec()
            }),
        ];
        let dir = out_dir.join("frames");
        super::create_dir(&dir)?;
        Ok(Series {
            dir,
            pvd: out_dir.join("frames.pvd"),
            frames: Vec::new(),
            heat_capacity,
            mass: st.mass.clone(),
            fixed,
            volume: f64_field("volume", &volume),
            previous: None,
        })
    }

    /// Write the frame of the snapshot at time `t` and rewrite `frames.pvd` to include it.
    pub fn write(&mut self, t: f64, snap: &Snapshot) -> Result<()> {
        let temperature = &snap.temperature;
        let rate: Vec<f64> = match &self.previous {
            Some((t0, prev)) if t > *t0 => (0..temperature.len())
                .map(|i| self.heat_capacity[i] * (temperature[i] - prev[i]) / (t - t0))
                .collect(),
            _ => vec![0.0; temperature.len()],
        };
        let name = format!("{:05}.vtu", self.frames.len());
        let copy = |f: &Field| Field {
            name: f.name,
            vtk_type: f.vtk_type,
            components: f.components,
            bytes: f.bytes.clone(),
        };
        let mut fields = vec![f64_field("heat_rate", &rate)];
        fields.extend(self.fixed[..3].iter().map(copy));
        match &snap.motion {
            Some(m) => {
                let volume: Vec<f64> = self
                    .mass
                    .iter()
                    .zip(&m.density)
                    .map(|(m, rho)| m / rho)
                    .collect();
                fields.push(f64_field("volume", &volume));
            }
            None => fields.push(copy(&self.volume)),
        }
        fields.extend(self.fixed[3..].iter().map(copy));
        if let Some(m) = &snap.motion {
            fields.push(vector_field("velocity", &m.velocity));
            fields.push(vector_field("displacement", &m.displacement));
            fields.push(f64_field("density", &m.density));
            fields.push(f64_field("pressure", &m.pressure));
            fields.push(f64_field("von_mises", &m.von_mises));
            if let Some(p) = &m.plastic {
                fields.push(f64_field("plastic_strain", &p.plastic_strain));
                fields.push(f64_field("plastic_strain_rate", &p.plastic_strain_rate));
            }
        }
        write_frame(
            &self.dir.join(&name),
            &snap.position,
            temperature,
            t,
            &fields,
        )?;
        self.frames.push((t, format!("frames/{name}")));
        write_collection(&self.pvd, &self.frames)?;
        self.previous = Some((t, temperature.to_vec()));
        Ok(())
    }

    /// The frames so far and the last one's temperatures (the next heat rate needs them),
    /// for a checkpoint.
    pub fn progress(&self) -> (Vec<(f64, String)>, Option<Frame>) {
        (self.frames.clone(), self.previous.clone())
    }

    /// Continue from a checkpoint's [`Series::progress`]; temperatures of another particle
    /// count are refused.
    pub fn restore(&mut self, frames: &[(f64, String)], previous: Option<Frame>) -> Result<()> {
        if previous
            .as_ref()
            .is_some_and(|p| p.1.len() != self.heat_capacity.len())
        {
            return Err(crate::error::Error::Input {
                file: crate::checkpoint::FILE.into(),
                message: format!(
                    "the checkpoint's last frame does not have the scene's {} particles",
                    self.heat_capacity.len()
                ),
            });
        }
        self.frames = frames.to_vec();
        self.previous = previous;
        Ok(())
    }
}

/// One frame: points, `temperature`, then `extra` point-data arrays.
pub fn write_frame(
    path: &Path,
    position: &[[f64; 3]],
    temperature: &[f64],
    time: f64,
    extra: &[Field],
) -> Result<()> {
    let n = position.len();
    let points: Vec<u8> = position
        .iter()
        .flat_map(|p| p.iter().flat_map(|c| c.to_le_bytes()))
        .collect();
    let temps: Vec<u8> = temperature.iter().flat_map(|t| t.to_le_bytes()).collect();
    let conn: Vec<u8> = (0..n as i64).flat_map(|i| i.to_le_bytes()).collect();
    let offs: Vec<u8> = (1..=n as i64).flat_map(|i| i.to_le_bytes()).collect();
    let types: Vec<u8> = vec![1u8; n]; // VTK_VERTEX
    write_atomic(path, |w| {
        writeln!(w, r#"<?xml version="1.0"?>"#)?;
        writeln!(
            w,
            r#"<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64">"#
        )?;
        writeln!(w, "<UnstructuredGrid>")?;
        writeln!(
            w,
            r#"<FieldData><DataArray type="Float64" Name="TimeValue" NumberOfTuples="1" format="ascii">{time}</DataArray></FieldData>"#
        )?;
        writeln!(w, r#"<Piece NumberOfPoints="{n}" NumberOfCells="{n}">"#)?;
        writeln!(w, r#"<PointData Scalars="temperature">"#)?;
        writeln!(
            w,
            r#"<DataArray type="Float64" Name="temperature" format="binary">{}</DataArray>"#,
            b64_block(&temps)
        )?;
        for f in extra {
            let components = match f.components {
                1 => String::new(),
                c => format!(r#" NumberOfComponents="{c}""#),
            };
            writeln!(
                w,
                r#"<DataArray type="{}" Name="{}"{components} format="binary">{}</DataArray>"#,
                f.vtk_type,
                f.name,
                b64_block(&f.bytes)
            )?;
        }
        writeln!(w, "</PointData>")?;
        writeln!(
            w,
            r#"<Points><DataArray type="Float64" NumberOfComponents="3" format="binary">{}</DataArray></Points>"#,
            b64_block(&points)
        )?;
        writeln!(w, "<Cells>")?;
        writeln!(
            w,
            r#"<DataArray type="Int64" Name="connectivity" format="binary">{}</DataArray>"#,
            b64_block(&conn)
        )?;
        writeln!(
            w,
            r#"<DataArray type="Int64" Name="offsets" format="binary">{}</DataArray>"#,
            b64_block(&offs)
        )?;
        writeln!(
            w,
            r#"<DataArray type="UInt8" Name="types" format="binary">{}</DataArray>"#,
            b64_block(&types)
        )?;
        writeln!(w, "</Cells>")?;
        writeln!(w, "</Piece>\n</UnstructuredGrid>\n</VTKFile>")?;
        Ok(())
    })
}

/// `frames.pvd`: a collection of `(time, relative path)`.
pub fn write_collection(path: &Path, frames: &[(f64, String)]) -> Result<()> {
    write_atomic(path, |w| {
        writeln!(w, r#"<?xml version="1.0"?>"#)?;
        writeln!(
            w,
            r#"<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">"#
        )?;
        writeln!(w, "<Collection>")?;
        for (t, file) in frames {
            writeln!(
                w,
                r#"<DataSet timestep="{t}" group="" part="0" file="{file}"/>"#
            )?;
        }
        writeln!(w, "</Collection>\n</VTKFile>")?;
        Ok(())
    })
}

/// Read temperatures, positions and (when present) spacings back from a frame this module
/// wrote.
pub fn read_frame(path: &Path) -> Result<super::csv::ParticleTable> {
    let bad = |message: &str| Error::Input {
        file: path.display().to_string(),
        message: message.to_string(),
    };
    let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let array = |marker: &str| -> Result<Vec<u8>> {
        let at = text
            .find(marker)
            .ok_or_else(|| bad("not a calor .vtu frame (missing data array)"))?;
        // From the end of the marker: the tag it opens ends at the next '>'.
        let rest = &text[at + marker.len()..];
        let start = rest.find('>').ok_or_else(|| bad("malformed DataArray"))? + 1;
        let end = rest
            .find("</DataArray>")
            .ok_or_else(|| bad("malformed DataArray"))?;
        let raw = base64::engine::general_purpose::STANDARD
            .decode(rest[start..end].trim())
            .map_err(|_| bad("bad base64 data"))?;
        if raw.len() < 8 {
            return Err(bad("truncated data array"));
        }
        Ok(raw[8..].to_vec())
    };
    let f64s = |b: Vec<u8>| -> Vec<f64> {
        b.chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
            .collect()
    };
    let temperature = f64s(array(r#"Name="temperature""#)?);
    let pts = f64s(array(r#"<Points><DataArray"#)?);
    if pts.len() != 3 * temperature.len() || temperature.is_empty() {
        return Err(bad("point and temperature counts disagree"));
    }
    let position = pts.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    // Frames from before `spacing` was written: estimated by the renderer.
    let spacing = if text.contains(r#"Name="spacing""#) {
        f64s(array(r#"Name="spacing""#)?)
    } else {
        vec![0.0; temperature.len()]
    };
    if spacing.len() != temperature.len() {
        return Err(bad("spacing and temperature counts disagree"));
    }
    let n = temperature.len();
    // A moving scene's frame: its motion arrays (all of them, each one value per point).
    let motion = if text.contains(r#"Name="velocity""#) {
        let vec3 = |v: Vec<f64>| -> Vec<[f64; 3]> {
            v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect()
        };
        let m = crate::snapshot::Motion {
            velocity: vec3(f64s(array(r#"Name="velocity""#)?)),
            displacement: vec3(f64s(array(r#"Name="displacement""#)?)),
            density: f64s(array(r#"Name="density""#)?),
            pressure: f64s(array(r#"Name="pressure""#)?),
            von_mises: f64s(array(r#"Name="von_mises""#)?),
            plastic: if text.contains(r#"Name="plastic_strain""#) {
                Some(crate::snapshot::Plastic {
                    plastic_strain: f64s(array(r#"Name="plastic_strain""#)?),
                    plastic_strain_rate: f64s(array(r#"Name="plastic_strain_rate""#)?),
                })
            } else {
                None
            },
        };
        if [
            m.velocity.len(),
            m.displacement.len(),
            m.density.len(),
            m.pressure.len(),
            m.von_mises.len(),
            m.plastic.as_ref().map_or(n, |p| p.plastic_strain.len()),
            m.plastic
                .as_ref()
                .map_or(n, |p| p.plastic_strain_rate.len()),
        ]
        .iter()
        .any(|&k| k != n)
        {
            return Err(bad("motion arrays and temperature counts disagree"));
        }
        Some(m)
    } else {
        None
    };
    Ok(super::csv::ParticleTable {
        position,
        spacing,
        temperature,
        motion,
    })
}

/// The `(time, frame path)` entries of a `.pvd` collection, in file order; paths relative
/// to the collection's folder.
pub fn read_collection(path: &Path) -> Result<Vec<(f64, PathBuf)>> {
    let bad = |message: String| Error::Input {
        file: path.display().to_string(),
        message,
    };
    let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let base = path.parent().unwrap_or(Path::new("."));
    let attr = |tag: &str, name: &str| -> Option<String> {
        let at = tag.find(&format!("{name}=\""))? + name.len() + 2;
        let end = tag[at..].find('"')?;
        Some(tag[at..at + end].to_string())
    };
    let mut out = Vec::new();
    for (k, chunk) in text.split("<DataSet").skip(1).enumerate() {
        let tag = &chunk[..chunk.find('>').unwrap_or(chunk.len())];
        let time = attr(tag, "timestep")
            .and_then(|t| t.parse::<f64>().ok())
            .ok_or_else(|| bad(format!("DataSet {k} has no numeric timestep")))?;
        let file = attr(tag, "file").ok_or_else(|| bad(format!("DataSet {k} has no file")))?;
        out.push((time, base.join(file)));
    }
    if out.is_empty() {
        return Err(bad(
            "no DataSet in the collection (not a .pvd series?)".into()
        ));
    }
    Ok(out)
}
