//! ParaView output: `frames/NNNNN.vtu` (VTK XML unstructured grid of vertices, binary
//! base64 data) and `frames.pvd` listing them with their times.

use std::path::Path;

use base64::Engine;

use super::write_atomic;
use crate::error::Result;
use crate::setup::State;

fn b64_block(bytes: &[u8]) -> String {
    // VTK binary inline: a UInt64 byte count, then the data, base64 encoded together.
    let mut buf = Vec::with_capacity(8 + bytes.len());
    buf.extend_from_slice(&(bytes.len() as u64).to_le_bytes());
    buf.extend_from_slice(bytes);
    base64::engine::general_purpose::STANDARD.encode(buf)
}

pub fn write_frame(path: &Path, state: &State, temperature: &[f64], time: f64) -> Result<()> {
    let n = state.len();
    let points: Vec<u8> = state
        .position
        .iter()
        .flat_map(|p| p.iter().flat_map(|c| c.to_le_bytes()))
        .collect();
    let temps: Vec<u8> = temperature.iter().flat_map(|t| t.to_le_bytes()).collect();
    let mats: Vec<u8> = state
        .material
        .iter()
        .flat_map(|m| (*m as i32).to_le_bytes())
        .collect();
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
        writeln!(
            w,
            r#"<DataArray type="Int32" Name="material" format="binary">{}</DataArray>"#,
            b64_block(&mats)
        )?;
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

/// Read temperatures and positions back from a frame this module wrote.
pub fn read_frame(path: &Path) -> Result<super::csv::ParticleTable> {
    use crate::error::Error;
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
        let rest = &text[at..];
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
    let pts = f64s(array(r#"NumberOfComponents="3""#)?);
    if pts.len() != 3 * temperature.len() || temperature.is_empty() {
        return Err(bad("point and temperature counts disagree"));
    }
    let position = pts.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    Ok(super::csv::ParticleTable {
        position,
        spacing: vec![0.0; temperature.len()],
        temperature,
    })
}
