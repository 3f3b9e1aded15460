//! Minimal binary VTK XML writer for SPH particle snapshots.
//!
//! Each snapshot is written as a VTK XML *UnstructuredGrid* (`.vtu`) file
//! whose particles are the grid points, with one `VTK_VERTEX` cell (type 1)
//! per particle so that ParaView renders them without a glyph filter. Point
//! coordinates are `Float64` with three components (2-D runs set `z = 0`);
//! per-particle fields are written as `PointData` arrays (`Float64` scalars,
//! `Float64` 3-vectors or `Int32` integers). All array payloads go into a
//! single `<AppendedData encoding="raw">` section (no base64, no compression)
//! with `header_type="UInt64"` and `byte_order="LittleEndian"`, which is the
//! fastest layout both to write and to read. A snapshot may also carry its
//! simulation time as the `FieldData` array `TimeValue`, which ParaView uses
//! as the time of a stand-alone file. A [`PvdSeries`] collects snapshots into
//! a ParaView `.pvd` collection (time → file) for animation.
//!
//! Format reference: *VTK File Formats*, the "XML File Formats" section
//! (<https://docs.vtk.org/en/latest/design_documents/VTKFileFormats.html>;
//! older PDF: "File Formats for VTK Version 4.2",
//! <https://vtk.org/wp-content/uploads/2015/04/file-formats.pdf>). In the raw
//! appended encoding every array is stored as a `UInt64` byte count followed
//! by the little-endian values, and a `DataArray`'s `offset` attribute is the
//! position of its byte count relative to the byte after the leading `_`.
//!
//! # Block order
//!
//! The appended blocks are stored in the *reverse* of the order in which their
//! `DataArray` elements appear in the XML (`types`, `offsets`,
//! `connectivity`, `Points`, the point-data fields from last to first,
//! `TimeValue`), so the offsets decrease down the document. VTK, ParaView and
//! pyvista read every array by its offset and do not care about the order.
//! meshio (5.3.5) does: it converts the raw section to base64 in one pass over
//! the blocks, and for the block at raw offset `i` it takes the *first*
//! `DataArray` in document order whose `offset` attribute is the string `i`,
//! then rewrites that attribute to the block's base64 position (about 4/3 of
//! the raw one). An array already rewritten can thus carry the raw offset of a
//! later block and steal it, silently: in the layout written before (time,
//! Points, fields, cells), `pressure`'s base64 offset always equals
//! `gamma_dot`'s raw offset, so meshio swapped the two. Blocks in document
//! order still collide for some sizes (3 or 6 particles, every multiple of 3
//! without `TimeValue`). In reverse order the arrays not yet converted come
//! first in the document and their raw offsets differ from `i`, so the first
//! match is always the block's own array, for any sizes and fields.
//!
//! One-component arrays carry no `NumberOfComponents` attribute (its default
//! is 1), as in the files VTK itself writes: meshio reshapes an array with an
//! explicit `NumberOfComponents="1"` to `(n, 1)`, where VTK and pyvista return
//! `(n,)`.
//!
//! All files are written atomically via [`super::atomic`], so a viewer never
//! sees a truncated snapshot.
//!
//! (About 800 lines, over the project's 700: 515 lines of writer, the rest its layout tests.)

use std::collections::HashSet;
use std::fmt::Write as _;
use std::io::{self, Write};
use std::path::Path;

use super::atomic::write_atomic_with;

/// The values of one per-point field, one entry per point.
#[derive(Clone, Copy, Debug)]
pub enum FieldData<'a> {
    /// One `Float64` per point (e.g. pressure, density).
    Scalar(&'a [f64]),
    /// One `Float64` 3-vector per point (e.g. velocity; `z = 0` in 2-D).
    Vector(&'a [[f64; 3]]),
    /// One `Int32` per point (e.g. particle kind, material id).
    Int(&'a [i32]),
}

impl FieldData<'_> {
    /// Number of tuples (points) in the field.
    pub fn len(&self) -> usize {
        match self {
            FieldData::Scalar(v) => v.len(),
            FieldData::Vector(v) => v.len(),
            FieldData::Int(v) => v.len(),
        }
    }

    /// Whether the field has no tuples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// VTK `NumberOfComponents` of the field.
    pub fn components(&self) -> usize {
        match self {
            FieldData::Vector(_) => 3,
            FieldData::Scalar(_) | FieldData::Int(_) => 1,
        }
    }

    /// VTK XML `type` attribute of the field.
    pub fn vtk_type(&self) -> &'static str {
        match self {
            FieldData::Scalar(_) | FieldData::Vector(_) => "Float64",
            FieldData::Int(_) => "Int32",
        }
    }

    /// Size in bytes of the raw payload (without the `UInt64` byte count).
    fn payload_bytes(&self) -> u64 {
        let per_value: u64 = match self {
            FieldData::Scalar(_) | FieldData::Vector(_) => 8,
            FieldData::Int(_) => 4,
        };
        self.len() as u64 * self.components() as u64 * per_value
    }
}

/// A named per-point field to be written as VTK `PointData`.
#[derive(Clone, Copy, Debug)]
pub struct Field<'a> {
    /// Array name shown in ParaView. Must be non-empty and unique per file.
    pub name: &'a str,
    /// The values, one entry per point.
    pub data: FieldData<'a>,
}

impl<'a> Field<'a> {
    /// Convenience constructor for a scalar field.
    pub fn scalar(name: &'a str, values: &'a [f64]) -> Self {
        Field {
            name,
            data: FieldData::Scalar(values),
        }
    }

    /// Convenience constructor for a 3-vector field.
    pub fn vector(name: &'a str, values: &'a [[f64; 3]]) -> Self {
        Field {
            name,
            data: FieldData::Vector(values),
        }
    }

    /// Convenience constructor for an integer field.
    pub fn int(name: &'a str, values: &'a [i32]) -> Self {
        Field {
            name,
            data: FieldData::Int(values),
        }
    }
}

/// Writes a point-cloud `.vtu` snapshot (binary, raw appended) to `path`,
/// atomically, without a `TimeValue`. See [`write_vtu_at_time`] to embed the
/// simulation time.
///
/// Never panics.
///
/// # Errors
/// [`io::ErrorKind::InvalidInput`] if a field does not have `points.len()`
/// entries or field names are empty or duplicated; otherwise any I/O error of
/// the atomic write (the previous file at `path`, if any, is then untouched).
pub fn write_vtu(path: &Path, points: &[[f64; 3]], fields: &[Field]) -> io::Result<()> {
    write_vtu_impl(path, None, points, fields)
}

/// Like [`write_vtu`], but also stores `time_s` as the `FieldData` array
/// `TimeValue` (`Float64`, one tuple), so the file carries its own time.
///
/// # Errors
/// As [`write_vtu`]; additionally [`io::ErrorKind::InvalidInput`] if `time_s`
/// is not finite.
pub fn write_vtu_at_time(
    path: &Path,
    time_s: f64,
    points: &[[f64; 3]],
    fields: &[Field],
) -> io::Result<()> {
    write_vtu_impl(path, Some(time_s), points, fields)
}

fn write_vtu_impl(
    path: &Path,
    time_s: Option<f64>,
    points: &[[f64; 3]],
    fields: &[Field],
) -> io::Result<()> {
    // Validate before touching the file system.
    validate(time_s, points, fields)?;
    write_atomic_with(path, |w| encode_vtu(w, time_s, points, fields))
}

/// Encodes a `.vtu` document into any writer (no atomicity, no file system).
///
/// This is the encoder used by [`write_vtu`] / [`write_vtu_at_time`]; it is
/// public for in-memory use and tests. For performance pass a buffered writer.
///
/// # Errors
/// The validation errors of [`write_vtu_at_time`] (checked before anything is
/// written), or errors of `w`.
pub fn encode_vtu<W: Write>(
    w: &mut W,
    time_s: Option<f64>,
    points: &[[f64; 3]],
    fields: &[Field],
) -> io::Result<()> {
    validate(time_s, points, fields)?;
    let n = points.len();
    let n64 = n as u64;

    // Offsets. The blocks are appended in the REVERSE of the order in which
    // their DataArray elements appear in the XML (see the module docs, "Block
    // order"): types, offsets, connectivity, Points, the fields from last to
    // first, TimeValue. Each block is an 8-byte UInt64 count plus its payload.
    let mut offset: u64 = 0;
    let mut next_offset = |payload: u64| {
        let this = offset;
        offset += 8 + payload;
        this
    };
    let types_off = next_offset(n64);
    let offs_off = next_offset(n64 * 8);
    let conn_off = next_offset(n64 * 8);
    let points_off = next_offset(n64 * 3 * 8);
    let mut field_offs: Vec<u64> = fields
        .iter()
        .rev()
        .map(|f| next_offset(f.data.payload_bytes()))
        .collect();
    field_offs.reverse();
    let time_off = time_s.map(|_| next_offset(8));

    // ---- XML header -------------------------------------------------------
    let mut x = String::with_capacity(2048);
    // `fmt::Write` into a String cannot fail; ignore the Ok(()) results.
    let _ = writeln!(x, r#"<?xml version="1.0"?>"#);
    let _ = writeln!(
        x,
        r#"<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64">"#
    );
    let _ = writeln!(x, "  <UnstructuredGrid>");
    if let Some(off) = time_off {
        let _ = writeln!(x, "    <FieldData>");
        let _ = writeln!(
            x,
            r#"      <DataArray type="Float64" Name="TimeValue" NumberOfTuples="1" format="appended" offset="{off}"/>"#
        );
        let _ = writeln!(x, "    </FieldData>");
    }
    let _ = writeln!(x, r#"    <Piece NumberOfPoints="{n}" NumberOfCells="{n}">"#);
    // Active-attribute hints so ParaView colours by something sensible.
    let _ = write!(x, "      <PointData");
    if let Some(f) = fields
        .iter()
        .find(|f| matches!(f.data, FieldData::Scalar(_)))
    {
        let _ = write!(x, r#" Scalars="{}""#, xml_escape(f.name));
    }
    if let Some(f) = fields
        .iter()
        .find(|f| matches!(f.data, FieldData::Vector(_)))
    {
        let _ = write!(x, r#" Vectors="{}""#, xml_escape(f.name));
    }
    let _ = writeln!(x, ">");
    for (f, off) in fields.iter().zip(&field_offs) {
        // NumberOfComponents only when above its default of 1, as VTK's own
        // writer does: meshio returns (n, 1) arrays for an explicit "1".
        let comps = match f.data.components() {
            1 => String::new(),
            c => format!(r#" NumberOfComponents="{c}""#),
        };
        let _ = writeln!(
            x,
            r#"        <DataArray type="{}" Name="{}"{comps} format="appended" offset="{off}"/>"#,
            f.data.vtk_type(),
            xml_escape(f.name),
        );
    }
    let _ = writeln!(x, "      </PointData>");
    let _ = writeln!(x, "      <Points>");
    let _ = writeln!(
        x,
        r#"        <DataArray type="Float64" Name="Points" NumberOfComponents="3" format="appended" offset="{points_off}"/>"#
    );
    let _ = writeln!(x, "      </Points>");
    let _ = writeln!(x, "      <Cells>");
    let _ = writeln!(
        x,
        r#"        <DataArray type="Int64" Name="connectivity" format="appended" offset="{conn_off}"/>"#
    );
    let _ = writeln!(
        x,
        r#"        <DataArray type="Int64" Name="offsets" format="appended" offset="{offs_off}"/>"#
    );
    let _ = writeln!(
        x,
        r#"        <DataArray type="UInt8" Name="types" format="appended" offset="{types_off}"/>"#
    );
    let _ = writeln!(x, "      </Cells>");
    let _ = writeln!(x, "    </Piece>");
    let _ = writeln!(x, "  </UnstructuredGrid>");
    // The payload starts right after '_'. The newline before the closing tag
    // is required by some readers (meshio strips everything after the last
    // '\n' of the section).
    let _ = write!(x, "  <AppendedData encoding=\"raw\">\n   _");
    w.write_all(x.as_bytes())?;

    // ---- Appended binary blocks (same order as the offsets above) --------
    w.write_all(&n64.to_le_bytes())?;
    put_le(w, std::iter::repeat_n([VTK_VERTEX], n))?;
    w.write_all(&(n64 * 8).to_le_bytes())?;
    put_le(w, (1..=n64 as i64).map(i64::to_le_bytes))?;
    w.write_all(&(n64 * 8).to_le_bytes())?;
    put_le(w, (0..n64 as i64).map(i64::to_le_bytes))?;
    w.write_all(&(n64 * 3 * 8).to_le_bytes())?;
    put_le(w, points.as_flattened().iter().map(|v| v.to_le_bytes()))?;
    for f in fields.iter().rev() {
        w.write_all(&f.data.payload_bytes().to_le_bytes())?;
        match f.data {
            FieldData::Scalar(v) => put_le(w, v.iter().map(|x| x.to_le_bytes()))?,
            FieldData::Vector(v) => put_le(w, v.as_flattened().iter().map(|x| x.to_le_bytes()))?,
            FieldData::Int(v) => put_le(w, v.iter().map(|x| x.to_le_bytes()))?,
        }
    }
    if let Some(t) = time_s {
        w.write_all(&8u64.to_le_bytes())?;
        w.write_all(&t.to_le_bytes())?;
    }

    w.write_all(b"\n  </AppendedData>\n</VTKFile>\n")?;
    w.flush()
}

/// VTK cell type id of a single-point cell.
const VTK_VERTEX: u8 = 1;

/// Size of the stack buffer used to batch little-endian encodings. A multiple
/// of 8, so every value size (1, 4, 8 bytes) tiles it exactly.
const CHUNK: usize = 16 * 1024;

/// Writes a stream of fixed-size little-endian encodings in large batches.
fn put_le<W: Write, const N: usize>(
    w: &mut W,
    values: impl Iterator<Item = [u8; N]>,
) -> io::Result<()> {
    const { assert!(N > 0 && CHUNK.is_multiple_of(N)) };
    let mut buf = [0u8; CHUNK];
    let mut len = 0;
    for v in values {
        buf[len..len + N].copy_from_slice(&v);
        len += N;
        if len == CHUNK {
            w.write_all(&buf)?;
            len = 0;
        }
    }
    w.write_all(&buf[..len])
}

fn invalid(msg: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, msg)
}

fn validate(time_s: Option<f64>, points: &[[f64; 3]], fields: &[Field]) -> io::Result<()> {
    if let Some(t) = time_s {
        if !t.is_finite() {
            return Err(invalid(format!("vtu TimeValue must be finite, got {t}")));
        }
    }
    let mut seen = HashSet::with_capacity(fields.len());
    for f in fields {
        if f.name.is_empty() {
            return Err(invalid("vtu field with empty name".to_string()));
        }
        if !seen.insert(f.name) {
            return Err(invalid(format!("duplicate vtu field name {:?}", f.name)));
        }
        if f.data.len() != points.len() {
            return Err(invalid(format!(
                "vtu field {:?} has {} entries but there are {} points",
                f.name,
                f.data.len(),
                points.len()
            )));
        }
    }
    Ok(())
}

/// Escapes a string for use inside a double-quoted XML attribute.
fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            // Raw control characters are not allowed / not preserved in XML
            // attributes; write them as character references.
            c if (c as u32) < 0x20 => {
                let _ = write!(out, "&#{};", c as u32);
            }
            c => out.push(c),
        }
    }
    out
}

/// Significant decimal digits of a `.pvd` time (`f64::DIGITS`: every
/// decimal of this many digits survives the trip through `f64` and back).
const PVD_TIME_DIGITS: usize = f64::DIGITS as usize;

/// The text of a `.pvd` time: `t` rounded to [`PVD_TIME_DIGITS`] significant
/// digits, in Rust's shortest round-trip form (`{:?}`: `0.0`, `0.15`,
/// `1e-7`). A time that already has at most 15 significant digits in its
/// shortest form is written unchanged and parses back to exactly `t`; a time
/// summed from steps (`0.15000000000000008`, an error of a few ulps) is
/// written as the decimal it approximates (`0.15`), within 5e-15 relative.
/// Non-finite times are written as Rust formats them.
fn pvd_time_text(t: f64) -> String {
    if !t.is_finite() {
        return format!("{t:?}");
    }
    let rounded = format!("{t:.prec$e}", prec = PVD_TIME_DIGITS - 1)
        .parse::<f64>()
        .unwrap_or(t);
    format!("{rounded:?}")
}

/// A ParaView `.pvd` collection: an ordered list of (time, file) entries,
/// with file paths relative to the directory of the `.pvd` file.
///
/// Entries are written in insertion order; push them with increasing times.
#[derive(Default, Clone, Debug)]
pub struct PvdSeries {
    entries: Vec<(f64, String)>,
}

impl PvdSeries {
    /// An empty collection.
    pub fn new() -> Self {
        Self::default()
    }

    /// Appends a snapshot at simulation time `time_s` stored in
    /// `relative_file` (relative to the `.pvd`'s directory, `/`-separated).
    pub fn push(&mut self, time_s: f64, relative_file: &str) {
        self.entries.push((time_s, relative_file.to_string()));
    }

    /// The (time, relative file) entries in insertion order.
    pub fn entries(&self) -> &[(f64, String)] {
        &self.entries
    }

    /// Number of snapshots in the collection.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// Whether the collection has no snapshots.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Renders the `.pvd` XML document.
    ///
    /// Each time is printed as `pvd_time_text` does it: the shortest round-trip
    /// form of the time rounded to 15 significant digits, so that a time
    /// summed from steps (`0.15000000000000008`) reads `0.15`. The `.vtu`
    /// files keep the exact `f64` in `TimeValue`.
    ///
    /// # Errors
    /// [`io::ErrorKind::InvalidInput`] if any time is not finite.
    pub fn to_xml(&self) -> io::Result<String> {
        let mut x = String::with_capacity(128 + 80 * self.entries.len());
        x.push_str("<?xml version=\"1.0\"?>\n");
        x.push_str(
            "<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n",
        );
        x.push_str("  <Collection>\n");
        // The previous entry's (time, written value), to keep increasing
        // times increasing after the rounding.
        let mut prev: Option<(f64, f64)> = None;
        for &(t, ref file) in &self.entries {
            if !t.is_finite() {
                return Err(invalid(format!(
                    "pvd time for {file:?} must be finite, got {t}"
                )));
            }
            let mut text = pvd_time_text(t);
            let mut written = text.parse::<f64>().unwrap_or(t);
            if let Some((prev_t, prev_written)) = prev {
                if t > prev_t && written <= prev_written {
                    text = format!("{t:?}");
                    written = t;
                }
            }
            prev = Some((t, written));
            let _ = writeln!(
                x,
                r#"    <DataSet timestep="{text}" group="" part="0" file="{}"/>"#,
                xml_escape(file)
            );
        }
        x.push_str("  </Collection>\n</VTKFile>\n");
        Ok(x)
    }

    /// Writes the collection to `path` atomically (rewrite it after each
    /// snapshot so an interrupted run still leaves a valid `.pvd`).
    ///
    /// # Errors
    /// As [`PvdSeries::to_xml`], or any I/O error of the atomic write.
    pub fn write(&self, path: &Path) -> io::Result<()> {
        let xml = self.to_xml()?;
        super::atomic::write_atomic(path, xml.as_bytes())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn encode(time: Option<f64>, points: &[[f64; 3]], fields: &[Field]) -> Vec<u8> {
        let mut v = Vec::new();
        encode_vtu(&mut v, time, points, fields).expect("encode");
        v
    }

    /// Splits an encoded file into (XML header text, raw appended payload).
    fn split(bytes: &[u8]) -> (String, &[u8]) {
        let marker = b"<AppendedData encoding=\"raw\">\n   _";
        let start = bytes
            .windows(marker.len())
            .position(|w| w == marker)
            .expect("appended marker")
            + marker.len();
        let tail = b"\n  </AppendedData>\n</VTKFile>\n";
        assert!(bytes.ends_with(tail));
        let header = String::from_utf8(bytes[..start].to_vec()).expect("utf8 header");
        (header, &bytes[start..bytes.len() - tail.len()])
    }

    /// Extracts the `offset` attribute of the DataArray named `name`.
    fn offset_of(header: &str, name: &str) -> usize {
        let key = format!("Name=\"{name}\"");
        let line = header
            .lines()
            .find(|l| l.contains(&key))
            .unwrap_or_else(|| panic!("no array {name}"));
        let i = line.find("offset=\"").expect("offset attr") + 8;
        let j = line[i..].find('"').expect("closing quote") + i;
        line[i..j].parse().expect("offset number")
    }

    fn block(payload: &[u8], offset: usize) -> &[u8] {
        let mut n = [0u8; 8];
        n.copy_from_slice(&payload[offset..offset + 8]);
        let len = u64::from_le_bytes(n) as usize;
        &payload[offset + 8..offset + 8 + len]
    }

    fn f64s(b: &[u8]) -> Vec<f64> {
        b.chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
            .collect()
    }

    #[test]
    fn layout_and_offsets_round_trip() {
        let pts = [[0.0, 1.0, 0.0], [2.5, -3.0, 0.0], [1e-300, 7.0, 0.0]];
        let p = [1.0, 2.0, f64::MAX];
        let v = [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [-7.0, 8.5, 0.0]];
        let k = [0, -5, i32::MAX];
        let fields = [
            Field::scalar("pressure", &p),
            Field::vector("velocity", &v),
            Field::int("kind", &k),
        ];
        let bytes = encode(Some(0.125), &pts, &fields);
        let (h, payload) = split(&bytes);
        assert!(h.contains(r#"header_type="UInt64""#));
        assert!(h.contains(r#"byte_order="LittleEndian""#));
        assert!(h.contains(r#"<Piece NumberOfPoints="3" NumberOfCells="3">"#));
        assert!(h.contains(r#"Scalars="pressure" Vectors="velocity""#));
        assert!(h.contains(r#"<DataArray type="Int32" Name="kind" format="appended""#));
        assert!(h.contains(r#"Name="velocity" NumberOfComponents="3""#));
        assert!(!h.contains(r#"NumberOfComponents="1""#));
        assert!(!h.contains("ascii") && !h.contains("base64"));

        assert_eq!(f64s(block(payload, offset_of(&h, "TimeValue"))), [0.125]);
        assert_eq!(
            f64s(block(payload, offset_of(&h, "Points"))),
            pts.as_flattened()
        );
        assert_eq!(f64s(block(payload, offset_of(&h, "pressure"))), p);
        assert_eq!(
            f64s(block(payload, offset_of(&h, "velocity"))),
            v.as_flattened()
        );
        let kind: Vec<i32> = block(payload, offset_of(&h, "kind"))
            .chunks_exact(4)
            .map(|c| i32::from_le_bytes(c.try_into().expect("4 bytes")))
            .collect();
        assert_eq!(kind, k);
        let i64s = |b: &[u8]| -> Vec<i64> {
            b.chunks_exact(8)
                .map(|c| i64::from_le_bytes(c.try_into().expect("8 bytes")))
                .collect()
        };
        assert_eq!(
            i64s(block(payload, offset_of(&h, "connectivity"))),
            [0, 1, 2]
        );
        assert_eq!(i64s(block(payload, offset_of(&h, "offsets"))), [1, 2, 3]);
        assert_eq!(block(payload, offset_of(&h, "types")), [1, 1, 1]);

        // Blocks tile the payload exactly, with nothing left over.
        let mut off = 0;
        while off < payload.len() {
            off += 8 + block(payload, off).len();
        }
        assert_eq!(off, payload.len());
    }

    #[test]
    fn no_time_means_no_field_data() {
        let bytes = encode(None, &[[0.0; 3]], &[]);
        let (h, payload) = split(&bytes);
        assert!(!h.contains("FieldData"));
        assert!(!h.contains("Scalars="));
        // types (8 + 1 bytes), offsets (8 + 8), connectivity (8 + 8), Points.
        assert_eq!(offset_of(&h, "types"), 0);
        assert_eq!(offset_of(&h, "Points"), 41);
        assert_eq!(f64s(block(payload, 41)), [0.0, 0.0, 0.0]);
    }

    /// The blocks follow the reverse of the XML order, each right after the
    /// one before (the layout meshio reads right; see the module docs).
    #[test]
    fn blocks_are_in_reverse_document_order() {
        let pts = [[0.0; 3]; 3];
        let a = [1.0; 3];
        let v = [[2.0; 3]; 3];
        let k = [3; 3];
        let fields = [
            Field::scalar("a", &a),
            Field::vector("v", &v),
            Field::int("k", &k),
        ];
        for time in [Some(0.5), None] {
            let bytes = encode(time, &pts, &fields);
            let (h, payload) = split(&bytes);
            let offsets: Vec<usize> = h
                .lines()
                .filter(|l| l.contains("<DataArray"))
                .map(|l| {
                    let name = l.split("Name=\"").nth(1).expect("name");
                    offset_of(&h, &name[..name.find('"').expect("quote")])
                })
                .collect();
            assert_eq!(offsets.len(), 7 + usize::from(time.is_some()));
            assert_eq!(offsets.last(), Some(&0));
            for pair in offsets.windows(2) {
                let next_start = pair[1] + 8 + block(payload, pair[1]).len();
                assert_eq!(pair[0], next_start, "{offsets:?}");
            }
            assert_eq!(
                offsets[0] + 8 + block(payload, offsets[0]).len(),
                payload.len()
            );
        }
    }

    #[test]
    fn pvd_time_text_rounds_to_15_digits() {
        // Source: Rust's `{:?}` of f64 is the shortest round-trip form; the
        // expected texts are the decimals those times approximate.
        let sum = (0..60).fold(0.0, |t: f64, _| t + 0.0025);
        assert_eq!(format!("{sum:?}"), "0.15000000000000008");
        assert_eq!(pvd_time_text(sum), "0.15");
        assert_eq!(pvd_time_text(0.1 + 0.2), "0.3");
        assert_eq!(pvd_time_text(0.0), "0.0");
        assert_eq!(pvd_time_text(2.0), "2.0");
        assert_eq!(pvd_time_text(1e-7), "1e-7");
        assert_eq!(pvd_time_text(0.0275), "0.0275");
        // Up to 15 significant digits: written unchanged, exact round trip.
        for t in [0.123456789012345, 12345.6789012345, 1.5e-300, 9.99e300] {
            assert_eq!(pvd_time_text(t), format!("{t:?}"));
            assert_eq!(pvd_time_text(t).parse::<f64>(), Ok(t));
        }
        // 17 digits: rounded, within 5e-15 relative.
        let t = 1.0 / 3.0;
        assert_eq!(pvd_time_text(t), "0.333333333333333");
    }

    #[test]
    fn pvd_times_stay_increasing_after_rounding() {
        let a: f64 = 0.1;
        let b = f64::from_bits(a.to_bits() + 1);
        let mut s = PvdSeries::new();
        s.push(a, "a.vtu");
        s.push(b, "b.vtu");
        let x = s.to_xml().expect("xml");
        assert!(
            x.contains(r#"timestep="0.1" group="" part="0" file="a.vtu""#),
            "{x}"
        );
        assert!(
            x.contains(&format!(
                r#"timestep="{b:?}" group="" part="0" file="b.vtu""#
            )),
            "{x}"
        );
    }

    #[test]
    fn empty_point_set_is_valid() {
        let bytes = encode(Some(0.0), &[], &[Field::scalar("p", &[])]);
        let (h, payload) = split(&bytes);
        assert!(h.contains(r#"NumberOfPoints="0""#));
        // time block + 6 empty blocks (points, p, conn, offsets, types).
        assert_eq!(payload.len(), 16 + 5 * 8);
    }

    #[test]
    fn wrong_field_length_is_invalid_input() {
        let dir = std::env::temp_dir();
        let path = dir.join(format!("rheosph_vtk_bad_{}.vtu", std::process::id()));
        let err = write_vtu(
            &path,
            &[[0.0; 3]; 2],
            &[Field::scalar("p", &[1.0, 2.0]), Field::int("k", &[1])],
        )
        .expect_err("must fail");
        assert_eq!(err.kind(), io::ErrorKind::InvalidInput);
        assert!(err.to_string().contains("\"k\""), "{err}");
        assert!(!path.exists(), "nothing must be written on invalid input");
    }

    #[test]
    fn bad_names_and_time_are_invalid_input() {
        let pts = [[0.0; 3]];
        let one = [1.0];
        let cases: [(Option<f64>, Vec<Field>); 3] = [
            (None, vec![Field::scalar("", &one)]),
            (
                None,
                vec![Field::scalar("a", &one), Field::scalar("a", &one)],
            ),
            (Some(f64::NAN), vec![]),
        ];
        for (t, fields) in cases {
            let mut sink = Vec::new();
            let err = encode_vtu(&mut sink, t, &pts, &fields).expect_err("must fail");
            assert_eq!(err.kind(), io::ErrorKind::InvalidInput);
            assert!(sink.is_empty());
        }
    }

    #[test]
    fn names_are_xml_escaped() {
        let bytes = encode(None, &[[0.0; 3]], &[Field::scalar("a<b>&\"c'", &[1.0])]);
        let (h, _) = split(&bytes);
        assert!(h.contains(r#"Name="a&lt;b&gt;&amp;&quot;c&apos;""#));
    }

    #[test]
    fn pvd_xml() {
        let mut s = PvdSeries::new();
        assert!(s.is_empty());
        s.push(0.0, "snap_0000.vtu");
        s.push(1e-7, "out/snap&1.vtu");
        s.push(0.1, "snap_0002.vtu");
        assert_eq!(s.len(), 3);
        assert_eq!(s.entries()[1], (1e-7, "out/snap&1.vtu".to_string()));
        let x = s.to_xml().expect("xml");
        assert!(x.contains(r#"<VTKFile type="Collection""#));
        assert!(x.contains(r#"timestep="0.0" group="" part="0" file="snap_0000.vtu""#));
        assert!(x.contains(r#"timestep="1e-7" group="" part="0" file="out/snap&amp;1.vtu""#));
        assert!(x.contains(r#"timestep="0.1""#));
        s.push(f64::INFINITY, "x.vtu");
        assert_eq!(
            s.to_xml().expect_err("inf").kind(),
            io::ErrorKind::InvalidInput
        );
    }

    #[test]
    fn write_files_to_disk() {
        let dir = std::env::temp_dir().join(format!("rheosph_vtk_unit_{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("mkdir");
        let pts = [[1.0, 2.0, 0.0]];
        write_vtu_at_time(&dir.join("a.vtu"), 2.0, &pts, &[]).expect("vtu");
        write_vtu(&dir.join("b.vtu"), &pts, &[]).expect("vtu");
        let mut s = PvdSeries::new();
        s.push(2.0, "a.vtu");
        s.write(&dir.join("s.pvd")).expect("pvd");
        let a = std::fs::read(dir.join("a.vtu")).expect("read");
        assert_eq!(a, encode(Some(2.0), &pts, &[]));
        let pvd = std::fs::read_to_string(dir.join("s.pvd")).expect("read");
        assert_eq!(pvd, s.to_xml().expect("xml"));
        std::fs::remove_dir_all(&dir).ok();
    }
}
