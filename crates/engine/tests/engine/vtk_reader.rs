//! Reads the `.vtu` / `.pvd` files of `rheosph_engine::io::vtk` back with a reader written here,
//! independently of the writer, and compares every array with the values written, exactly
//! (bit for bit, so `-0.0`, NaN payloads and subnormals count; tolerance: none).
//!
//! The reader ([`reader`]) follows the format description, not the writer's code: *VTK File
//! Formats*, "XML File Formats" (<https://docs.vtk.org/en/latest/design_documents/VTKFileFormats.html>):
//! the XML header is parsed with plain string handling, each `DataArray` of
//! `format="appended"` is read at its `offset` (counted from the byte after the `_` of
//! `<AppendedData encoding="raw">`) as a `UInt64` little-endian byte count followed by the
//! values. The `.pvd` is a VTK `Collection` of `<DataSet timestep=".." file=".."/>`.
//!
//! The fixtures give every field values no other field has, so a reader that attaches a name
//! to another array's data fails here. [`meshio`] emulates the pass by which meshio 5.3.5 turns
//! the raw appended section into base64 (meshio's `vtu/_vtu.py`, `_parse_raw_binary`): it is
//! what made meshio return `gamma_dot`'s data under `pressure` (issue 17), and the tests check
//! that every file written, of any size, passes it.
//!
//! No outside tools are needed. `scripts/client_check.sh` compares the same kind of files as
//! read by VTK, ParaView, meshio and pyvista; it keeps this test's files when
//! `RHEOSPH_VTK_FIXTURE_DIR` is set (they are written there instead of a temporary folder).

use std::path::{Path, PathBuf};

use rheosph_engine::io::vtk::{write_vtu, write_vtu_at_time, Field, FieldData, PvdSeries};

/// An independent reader of the VTK XML files rheosph writes (UnstructuredGrid with raw
/// appended data, and PVD collections). Errors are strings naming what is wrong.
mod reader {
    use std::collections::HashMap;

    /// One XML start tag: element name, attributes in document order, and whether it is
    /// self-closing.
    #[derive(Debug, Clone)]
    pub struct Tag {
        pub name: String,
        pub attrs: Vec<(String, String)>,
        pub self_closing: bool,
    }

    impl Tag {
        pub fn get(&self, key: &str) -> Option<&str> {
            self.attrs
                .iter()
                .find(|(k, _)| k == key)
                .map(|(_, v)| v.as_str())
        }

        fn need(&self, key: &str) -> Result<&str, String> {
            self.get(key)
                .ok_or_else(|| format!("<{}> lacks attribute {key:?}", self.name))
        }
    }

    /// A start tag with its path of enclosing element names.
    #[derive(Debug, Clone)]
    pub struct Element {
        pub path: Vec<String>,
        pub tag: Tag,
    }

    fn unescape(s: &str) -> Result<String, String> {
        let mut out = String::with_capacity(s.len());
        let mut rest = s;
        while let Some(i) = rest.find('&') {
            out.push_str(&rest[..i]);
            let j = rest[i..]
                .find(';')
                .ok_or_else(|| format!("unterminated entity in {s:?}"))?;
            let ent = &rest[i + 1..i + j];
            let c = match ent {
                "amp" => '&',
                "lt" => '<',
                "gt" => '>',
                "quot" => '"',
                "apos" => '\'',
                _ => {
                    let code = if let Some(h) = ent.strip_prefix("#x") {
                        u32::from_str_radix(h, 16).ok()
                    } else if let Some(d) = ent.strip_prefix('#') {
                        d.parse().ok()
                    } else {
                        None
                    };
                    code.and_then(char::from_u32)
                        .ok_or_else(|| format!("unknown entity &{ent}; in {s:?}"))?
                }
            };
            out.push(c);
            rest = &rest[i + j + 1..];
        }
        out.push_str(rest);
        Ok(out)
    }

    fn parse_tag(body: &str) -> Result<Tag, String> {
        let (body, self_closing) = match body.strip_suffix('/') {
            Some(b) => (b, true),
            None => (body, false),
        };
        let body = body.trim();
        let name_end = body.find(char::is_whitespace).unwrap_or(body.len());
        let name = body[..name_end].to_string();
        if name.is_empty() {
            return Err(format!("tag without a name: <{body}>"));
        }
        let mut attrs = Vec::new();
        let mut rest = body[name_end..].trim_start();
        while !rest.is_empty() {
            let eq = rest
                .find('=')
                .ok_or_else(|| format!("attribute without '=' in <{body}>"))?;
            let key = rest[..eq].trim().to_string();
            let after = rest[eq + 1..].trim_start();
            let quote = after
                .chars()
                .next()
                .filter(|c| *c == '"' || *c == '\'')
                .ok_or_else(|| format!("unquoted attribute {key:?} in <{body}>"))?;
            let close = after[1..]
                .find(quote)
                .ok_or_else(|| format!("unterminated attribute {key:?} in <{body}>"))?;
            let value = unescape(&after[1..1 + close])?;
            if attrs.iter().any(|(k, _)| *k == key) {
                return Err(format!("duplicate attribute {key:?} in <{body}>"));
            }
            attrs.push((key, value));
            rest = after[close + 2..].trim_start();
        }
        Ok(Tag {
            name,
            attrs,
            self_closing,
        })
    }

    /// Parses XML text into its start tags (with their enclosing path). Checks that tags
    /// nest and close properly and that there is no text outside tags other than whitespace.
    /// If `stop_at` is given, parsing stops right after that start tag (whose element then
    /// stays open) and the byte index after its `>` is returned as well.
    pub fn elements(text: &str, stop_at: Option<&str>) -> Result<(Vec<Element>, usize), String> {
        let mut stack: Vec<String> = Vec::new();
        let mut out = Vec::new();
        let mut i = 0;
        while let Some(lt) = text[i..].find('<').map(|k| k + i) {
            if !text[i..lt].trim().is_empty() {
                return Err(format!("unexpected text {:?}", &text[i..lt]));
            }
            let rest = &text[lt..];
            if rest.starts_with("<?") {
                let end = rest.find("?>").ok_or("unterminated <?")?;
                i = lt + end + 2;
                continue;
            }
            if rest.starts_with("<!--") {
                let end = rest.find("-->").ok_or("unterminated comment")?;
                i = lt + end + 3;
                continue;
            }
            let gt = rest.find('>').ok_or("unterminated tag")?;
            let body = &rest[1..gt];
            i = lt + gt + 1;
            if let Some(name) = body.strip_prefix('/') {
                let name = name.trim();
                match stack.pop() {
                    Some(open) if open == name => {}
                    other => return Err(format!("</{name}> closes {other:?}")),
                }
                continue;
            }
            let tag = parse_tag(body)?;
            let name = tag.name.clone();
            let self_closing = tag.self_closing;
            out.push(Element {
                path: stack.clone(),
                tag,
            });
            if stop_at == Some(name.as_str()) {
                return Ok((out, i));
            }
            if !self_closing {
                stack.push(name);
            }
        }
        if !text[i..].trim().is_empty() {
            return Err(format!("unexpected trailing text {:?}", &text[i..]));
        }
        if let Some(stop) = stop_at {
            return Err(format!("no <{stop}> element"));
        }
        if !stack.is_empty() {
            return Err(format!("unclosed elements {stack:?}"));
        }
        Ok((out, i))
    }

    /// Decoded values of one array.
    #[derive(Debug, Clone, PartialEq)]
    pub enum Values {
        F64(Vec<f64>),
        I32(Vec<i32>),
        I64(Vec<i64>),
        U8(Vec<u8>),
    }

    impl Values {
        /// Bit patterns (f64 as its bits), for exact comparison including NaN and -0.0.
        pub fn bits(&self) -> Vec<u64> {
            match self {
                Values::F64(v) => v.iter().map(|x| x.to_bits()).collect(),
                Values::I32(v) => v.iter().map(|&x| x as u32 as u64).collect(),
                Values::I64(v) => v.iter().map(|&x| x as u64).collect(),
                Values::U8(v) => v.iter().map(|&x| u64::from(x)).collect(),
            }
        }
    }

    /// Where in the file a `DataArray` sits.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub enum Section {
        FieldData,
        PointData,
        Points,
        Cells,
    }

    #[derive(Debug, Clone)]
    pub struct Array {
        pub section: Section,
        pub name: String,
        pub vtk_type: String,
        pub components: usize,
        /// The `NumberOfComponents` attribute as written, if any.
        pub components_attr: Option<String>,
        /// The `offset` attribute as written, and its value.
        pub offset_text: String,
        pub offset: usize,
        /// The byte count stored before the values.
        pub block_bytes: usize,
        pub values: Values,
    }

    #[derive(Debug, Clone)]
    pub struct Vtu {
        pub n_points: usize,
        pub n_cells: usize,
        /// Attributes of `<PointData>` (active `Scalars` / `Vectors`).
        pub point_data_attrs: HashMap<String, String>,
        /// Every `DataArray`, in document order.
        pub arrays: Vec<Array>,
        /// The bytes between the `_` and `</AppendedData>`.
        pub region: Vec<u8>,
    }

    impl Vtu {
        pub fn array(&self, section: Section, name: &str) -> Result<&Array, String> {
            self.arrays
                .iter()
                .find(|a| a.section == section && a.name == name)
                .ok_or_else(|| format!("no {section:?} array {name:?}"))
        }

        pub fn names(&self, section: Section) -> Vec<&str> {
            self.arrays
                .iter()
                .filter(|a| a.section == section)
                .map(|a| a.name.as_str())
                .collect()
        }
    }

    fn parse_usize(tag: &Tag, key: &str) -> Result<usize, String> {
        let v = tag.need(key)?;
        v.parse()
            .map_err(|e| format!("<{}> {key}={v:?}: {e}", tag.name))
    }

    /// Parses a `.vtu` file of type UnstructuredGrid, one `Piece`, raw appended data with
    /// `UInt64` headers, little endian.
    pub fn parse_vtu(bytes: &[u8]) -> Result<Vtu, String> {
        let marker = b"<AppendedData";
        let cut = bytes
            .windows(marker.len())
            .position(|w| w == marker)
            .ok_or("no <AppendedData>")?;
        let head_end = cut
            + bytes[cut..]
                .iter()
                .position(|&b| b == b'>')
                .ok_or("unterminated <AppendedData>")?
            + 1;
        let head = std::str::from_utf8(&bytes[..head_end]).map_err(|e| format!("header: {e}"))?;
        let (els, _) = elements(head, Some("AppendedData"))?;
        let root = &els.first().ok_or("empty document")?.tag;
        if root.name != "VTKFile" {
            return Err(format!("root element <{}>", root.name));
        }
        for (k, want) in [
            ("type", "UnstructuredGrid"),
            ("byte_order", "LittleEndian"),
            ("header_type", "UInt64"),
        ] {
            if root.get(k) != Some(want) {
                return Err(format!("VTKFile {k}={:?}, expected {want:?}", root.get(k)));
            }
        }
        if root.get("compressor").is_some() {
            return Err("compressed data is not read here".into());
        }
        let appended = &els.last().ok_or("no elements")?.tag;
        if appended.get("encoding") != Some("raw") {
            return Err(format!(
                "AppendedData encoding={:?}",
                appended.get("encoding")
            ));
        }
        // The payload starts after optional whitespace and the underscore.
        let mut start = head_end;
        while start < bytes.len() && bytes[start].is_ascii_whitespace() {
            start += 1;
        }
        if bytes.get(start) != Some(&b'_') {
            return Err("appended data does not begin with '_'".into());
        }
        start += 1;
        let close = b"</AppendedData>";
        let close_at = bytes
            .windows(close.len())
            .rposition(|w| w == close)
            .filter(|&p| p >= start)
            .ok_or("no </AppendedData>")?;
        let tail = std::str::from_utf8(&bytes[close_at..]).map_err(|e| format!("tail: {e}"))?;
        let tail = tail.trim_end();
        if tail
            .strip_prefix("</AppendedData>")
            .map(str::trim)
            .filter(|t| *t == "</VTKFile>")
            .is_none()
        {
            return Err(format!("file does not end with the closing tags: {tail:?}"));
        }
        let region = &bytes[start..close_at];

        let pieces: Vec<&Element> = els.iter().filter(|e| e.tag.name == "Piece").collect();
        let [piece] = pieces.as_slice() else {
            return Err(format!("{} <Piece> elements, expected 1", pieces.len()));
        };
        let n_points = parse_usize(&piece.tag, "NumberOfPoints")?;
        let n_cells = parse_usize(&piece.tag, "NumberOfCells")?;
        let point_data_attrs = els
            .iter()
            .find(|e| e.tag.name == "PointData")
            .map(|e| e.tag.attrs.iter().cloned().collect())
            .unwrap_or_default();

        let mut arrays = Vec::new();
        for el in els.iter().filter(|e| e.tag.name == "DataArray") {
            let t = &el.tag;
            let parent = el.path.last().map(String::as_str);
            let section = match parent {
                Some("FieldData") => Section::FieldData,
                Some("PointData") => Section::PointData,
                Some("Points") => Section::Points,
                Some("Cells") => Section::Cells,
                other => return Err(format!("DataArray inside {other:?}")),
            };
            let grandparent = el
                .path
                .len()
                .checked_sub(2)
                .and_then(|k| el.path.get(k))
                .map(String::as_str);
            if section != Section::FieldData && grandparent != Some("Piece") {
                return Err(format!("{section:?} outside <Piece>: {:?}", el.path));
            }
            let name = t.need("Name")?.to_string();
            if t.get("format") != Some("appended") {
                return Err(format!("{name}: format={:?}", t.get("format")));
            }
            let components_attr = t.get("NumberOfComponents").map(str::to_string);
            let components = match components_attr {
                Some(_) => parse_usize(t, "NumberOfComponents")?,
                None => 1,
            };
            let tuples = match section {
                Section::FieldData => parse_usize(t, "NumberOfTuples")?,
                Section::PointData | Section::Points => n_points,
                Section::Cells => n_cells,
            };
            let offset_text = t.need("offset")?.to_string();
            let offset: usize = offset_text
                .parse()
                .map_err(|e| format!("{name}: offset {offset_text:?}: {e}"))?;
            let vtk_type = t.need("type")?.to_string();
            let size = match vtk_type.as_str() {
                "Float64" | "Int64" => 8,
                "Int32" => 4,
                "UInt8" => 1,
                other => return Err(format!("{name}: type {other} is not read here")),
            };
            let count_at = region.get(offset..offset + 8).ok_or_else(|| {
                format!(
                    "{name}: offset {offset} past the data ({} bytes)",
                    region.len()
                )
            })?;
            let block_bytes = u64::from_le_bytes(count_at.try_into().map_err(|_| "8 bytes")?);
            let block_bytes = usize::try_from(block_bytes).map_err(|e| format!("{name}: {e}"))?;
            let want = tuples * components * size;
            if block_bytes != want {
                return Err(format!(
                    "{name}: block holds {block_bytes} bytes, {tuples} x {components} {vtk_type} need {want}"
                ));
            }
            let data = region
                .get(offset + 8..offset + 8 + block_bytes)
                .ok_or_else(|| format!("{name}: block runs past the data"))?;
            let values = match vtk_type.as_str() {
                "Float64" => Values::F64(
                    data.chunks_exact(8)
                        .map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8])))
                        .collect(),
                ),
                "Int64" => Values::I64(
                    data.chunks_exact(8)
                        .map(|c| i64::from_le_bytes(c.try_into().unwrap_or([0; 8])))
                        .collect(),
                ),
                "Int32" => Values::I32(
                    data.chunks_exact(4)
                        .map(|c| i32::from_le_bytes(c.try_into().unwrap_or([0; 4])))
                        .collect(),
                ),
                _ => Values::U8(data.to_vec()),
            };
            arrays.push(Array {
                section,
                name,
                vtk_type,
                components,
                components_attr,
                offset_text,
                offset,
                block_bytes,
                values,
            });
        }
        for section in [Section::FieldData, Section::PointData, Section::Cells] {
            let names: Vec<&str> = arrays
                .iter()
                .filter(|a| a.section == section)
                .map(|a| a.name.as_str())
                .collect();
            for (k, n) in names.iter().enumerate() {
                if names[..k].contains(n) {
                    return Err(format!("duplicate {section:?} array {n:?}"));
                }
            }
        }
        Ok(Vtu {
            n_points,
            n_cells,
            point_data_attrs,
            arrays,
            region: region.to_vec(),
        })
    }

    /// One `<DataSet>` of a `.pvd`: the `timestep` text as written, its value, the file.
    #[derive(Debug, Clone, PartialEq)]
    pub struct PvdEntry {
        pub text: String,
        pub time: f64,
        pub file: String,
    }

    /// Parses a `.pvd` collection.
    pub fn parse_pvd(text: &str) -> Result<Vec<PvdEntry>, String> {
        let (els, _) = elements(text, None)?;
        let root = &els.first().ok_or("empty document")?.tag;
        if root.name != "VTKFile" || root.get("type") != Some("Collection") {
            return Err(format!(
                "root <{} type={:?}>, expected a VTK Collection",
                root.name,
                root.get("type")
            ));
        }
        if !els.iter().any(|e| e.tag.name == "Collection") {
            return Err("no <Collection>".into());
        }
        els.iter()
            .filter(|e| e.tag.name == "DataSet")
            .map(|e| {
                if e.path != ["VTKFile", "Collection"] {
                    return Err(format!("DataSet at {:?}", e.path));
                }
                let text = e.tag.need("timestep")?.to_string();
                let time = text
                    .parse::<f64>()
                    .map_err(|err| format!("timestep {text:?}: {err}"))?;
                let file = e.tag.need("file")?.to_string();
                Ok(PvdEntry { text, time, file })
            })
            .collect()
    }
}

/// Emulation of meshio 5.3.5's conversion of a raw appended section to base64
/// (`meshio/vtu/_vtu.py`, `_parse_raw_binary`, no compressor):
///
/// ```text
/// data = raw[i_start:i_stop].split(b"_", 1)[1].rsplit(b"\n", 1)[0]
/// i = 0
/// while i < len(data):
///     da_tag = root.find(f".//DataArray[@offset='{i}']")   # first in document order
///     da_tag.set("offset", str(len(arrays)))                # its base64 position
///     block_size = <header at data[i:]>
///     arrays += base64.b64encode(data[i : i + block_size + 8]).decode()
///     i += block_size + 8
/// ```
mod meshio {
    /// For each block of `data` in file order, the index (in document order) of the array
    /// that meshio attaches it to; `offsets` are the `offset` attribute texts in document
    /// order. Errors where meshio raises.
    pub fn assign(offsets: &[String], data: &[u8]) -> Result<Vec<(usize, usize)>, String> {
        let mut attrs: Vec<String> = offsets.to_vec();
        let mut b64_len = 0usize;
        let mut i = 0usize;
        let mut out = Vec::new();
        while i < data.len() {
            let key = i.to_string();
            let k = attrs
                .iter()
                .position(|a| *a == key)
                .ok_or_else(|| format!("Could not find .//DataArray[@offset='{i}']"))?;
            attrs[k] = b64_len.to_string();
            let head = data
                .get(i..i + 8)
                .ok_or_else(|| format!("block header at {i} past the data"))?;
            let size = u64::from_le_bytes(head.try_into().map_err(|_| "8 bytes")?) as usize;
            b64_len += (size + 8).div_ceil(3) * 4;
            out.push((i, k));
            i += size + 8;
        }
        Ok(out)
    }

    /// The data meshio walks: the section up to its last newline.
    pub fn data(region: &[u8]) -> &[u8] {
        match region.iter().rposition(|&b| b == b'\n') {
            Some(p) => &region[..p],
            None => &[],
        }
    }

    /// Names of the arrays meshio would read wrongly (another array's block, or none).
    pub fn misread(
        names: &[String],
        offsets: &[usize],
        data: &[u8],
    ) -> Result<Vec<String>, String> {
        let texts: Vec<String> = offsets.iter().map(usize::to_string).collect();
        let assigned = assign(&texts, data)?;
        let mut bad = Vec::new();
        for (k, name) in names.iter().enumerate() {
            let got: Vec<usize> = assigned
                .iter()
                .filter(|(_, owner)| *owner == k)
                .map(|(raw, _)| *raw)
                .collect();
            if got != [offsets[k]] {
                bad.push(name.clone());
            }
        }
        Ok(bad)
    }
}

use reader::{Section, Values};

// ---------------------------------------------------------------------------------------------
// Fixtures
// ---------------------------------------------------------------------------------------------

/// Where a test writes its files: `$RHEOSPH_VTK_FIXTURE_DIR/TAG` (kept, for
/// `scripts/client_check.sh`) if set, else a fresh temporary folder (removed by `done`).
struct OutDir {
    path: PathBuf,
    keep: bool,
}

impl OutDir {
    fn new(tag: &str) -> Self {
        let (path, keep) = match std::env::var_os("RHEOSPH_VTK_FIXTURE_DIR") {
            Some(d) if !d.is_empty() => (PathBuf::from(d).join(tag), true),
            _ => {
                let nanos = std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .map(|d| d.as_nanos())
                    .unwrap_or(0);
                let dir = std::env::temp_dir().join(format!(
                    "rheosph_vtk_reader_{tag}_{}_{nanos}",
                    std::process::id()
                ));
                (dir, false)
            }
        };
        if path.exists() {
            std::fs::remove_dir_all(&path).expect("clear fixture dir");
        }
        std::fs::create_dir_all(&path).expect("create fixture dir");
        OutDir { path, keep }
    }

    fn done(self) {
        if !self.keep {
            std::fs::remove_dir_all(&self.path).ok();
        }
    }
}

/// Owned values of one field, as written.
#[derive(Clone, Debug)]
enum Owned {
    Scalar(Vec<f64>),
    Vector(Vec<[f64; 3]>),
    Int(Vec<i32>),
}

impl Owned {
    fn as_data(&self) -> FieldData<'_> {
        match self {
            Owned::Scalar(v) => FieldData::Scalar(v),
            Owned::Vector(v) => FieldData::Vector(v),
            Owned::Int(v) => FieldData::Int(v),
        }
    }

    fn expected(&self) -> Values {
        match self {
            Owned::Scalar(v) => Values::F64(v.clone()),
            Owned::Vector(v) => Values::F64(v.as_flattened().to_vec()),
            Owned::Int(v) => Values::I32(v.clone()),
        }
    }

    fn vtk(&self) -> (&'static str, usize) {
        match self {
            Owned::Scalar(_) => ("Float64", 1),
            Owned::Vector(_) => ("Float64", 3),
            Owned::Int(_) => ("Int32", 1),
        }
    }
}

/// The values of one snapshot: points and named fields in write order.
struct Snapshot {
    time: f64,
    points: Vec<[f64; 3]>,
    fields: Vec<(&'static str, Owned)>,
}

impl Snapshot {
    fn fields(&self) -> Vec<Field<'_>> {
        self.fields
            .iter()
            .map(|(name, v)| Field {
                name,
                data: v.as_data(),
            })
            .collect()
    }

    fn write(&self, path: &Path) {
        write_vtu_at_time(path, self.time, &self.points, &self.fields()).expect("write vtu");
    }
}

/// Names of the particle fields of a run, in the order `run_output.rs` writes them.
const PARTICLE_FIELDS: [&str; 12] = [
    "velocity",
    "pressure",
    "density",
    "gamma_dot",
    "viscosity",
    "tau",
    "sigma_n",
    "tau_f_star",
    "eta_t",
    "theta",
    "failed",
    "id",
];

/// Names of the wall fields of a run, in write order.
const WALL_FIELDS: [&str; 4] = ["velocity", "normal", "depth", "wall"];

/// A particle snapshot in the layout of a real run (a vector, nine scalars, two ints), with
/// values that are not exact in decimal and that no two fields share: scalar `j` lies in
/// `[1000 (j + 1), 1000 (j + 1) + n)`, velocity components are below 100 in magnitude and not
/// integers, the ints lie in disjoint ranges. `theta` carries the special values (NaN, ±inf,
/// -0.0, a subnormal, extremes) in its first entries.
fn particle_snapshot(step: usize, n: usize) -> Snapshot {
    let s = step as f64;
    let mut fields = vec![(
        "velocity",
        Owned::Vector(
            (0..n)
                .map(|i| [1.0 / (i as f64 + 1.5), -(i as f64) * 0.3 - s - 0.25, 0.0])
                .collect(),
        ),
    )];
    for (j, name) in PARTICLE_FIELDS[1..10].iter().enumerate() {
        let base = 1000.0 * (j as f64 + 1.0);
        let mut v: Vec<f64> = (0..n)
            .map(|i| base + i as f64 / 7.0 + 1.0 / (j as f64 + 3.0) - 1e-9 * s)
            .collect();
        if *name == "theta" {
            let special = [
                f64::NAN,
                f64::INFINITY,
                f64::NEG_INFINITY,
                -0.0,
                4.9e-324,
                f64::MAX,
                f64::MIN_POSITIVE,
            ];
            for (x, sp) in v.iter_mut().zip(special) {
                *x = sp;
            }
        }
        fields.push((name, Owned::Scalar(v)));
    }
    fields.push((
        "failed",
        Owned::Int(
            (0..n)
                .map(|i| -((i % 2) as i32) - 10 - step as i32)
                .collect(),
        ),
    ));
    let mut id: Vec<i32> = (0..n)
        .map(|i| 100_000 + i as i32 + 1000 * step as i32)
        .collect();
    if let Some(last) = id.last_mut() {
        *last = i32::MAX;
    }
    fields.push(("id", Owned::Int(id)));
    Snapshot {
        time: 0.05 * s,
        points: (0..n)
            .map(|i| [0.1 * i as f64 + 0.01 * s, (i as f64 / 3.0).sin(), 0.0])
            .collect(),
        fields,
    }
}

/// A wall snapshot in the layout of a real run (two vectors, a scalar, an int), 3-D points.
fn wall_snapshot(n: usize) -> Snapshot {
    let f = |i: usize| i as f64;
    Snapshot {
        time: 0.0,
        points: (0..n)
            .map(|i| [f(i) * 0.01, -0.005 - f(i) / 3.0, 0.25 + f(i) / 9.0])
            .collect(),
        fields: vec![
            (
                "velocity",
                Owned::Vector(
                    (0..n)
                        .map(|i| [0.5 + f(i), -0.75, 1e-3 / (f(i) + 3.0)])
                        .collect(),
                ),
            ),
            (
                "normal",
                Owned::Vector(
                    (0..n)
                        .map(|i| {
                            [
                                (f(i) / 5.0).cos() * 10.0,
                                (f(i) / 5.0).sin() * 10.0,
                                -20.0 - f(i),
                            ]
                        })
                        .collect(),
                ),
            ),
            (
                "depth",
                Owned::Scalar((0..n).map(|i| 300.0 + f(i) / 7.0).collect()),
            ),
            (
                "wall",
                Owned::Int((0..n).map(|i| -1000 - i as i32).collect()),
            ),
        ],
    }
}

// ---------------------------------------------------------------------------------------------
// Checks
// ---------------------------------------------------------------------------------------------

/// Reads `path` and checks every array against `snap`, bit for bit, plus the cells, the
/// block tiling and meshio's pass. Returns the parsed file.
fn check_file(path: &Path, snap: &Snapshot, with_time: bool) -> Result<reader::Vtu, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let vtu = reader::parse_vtu(&bytes).map_err(|e| format!("{}: {e}", path.display()))?;
    let n = snap.points.len();
    let ctx = |what: &str| format!("{}: {what}", path.display());
    if vtu.n_points != n || vtu.n_cells != n {
        return Err(ctx(&format!(
            "{} points, {} cells, wrote {n}",
            vtu.n_points, vtu.n_cells
        )));
    }
    let same = |name: &str, got: &Values, want: &Values| -> Result<(), String> {
        if got.bits() == want.bits() && std::mem::discriminant(got) == std::mem::discriminant(want)
        {
            return Ok(());
        }
        let owner = snap
            .fields
            .iter()
            .find(|(_, v)| v.expected().bits() == got.bits())
            .map(|(o, _)| format!(" (the values written as {o:?})"))
            .unwrap_or_default();
        Err(ctx(&format!(
            "{name} read back wrong{owner}:\n got  {got:?}\n want {want:?}"
        )))
    };

    // Point data: every field written, under its name with its type and values, and no
    // other, in write order.
    for (name, v) in &snap.fields {
        let a = vtu.array(Section::PointData, name).map_err(|e| ctx(&e))?;
        let (ty, comps) = v.vtk();
        if a.vtk_type != ty || a.components != comps {
            return Err(ctx(&format!("{name}: {} x{}", a.vtk_type, a.components)));
        }
        same(name, &a.values, &v.expected())?;
    }
    let want_names: Vec<&str> = snap.fields.iter().map(|(n, _)| *n).collect();
    if vtu.names(Section::PointData) != want_names {
        return Err(ctx(&format!(
            "point data {:?}",
            vtu.names(Section::PointData)
        )));
    }
    let first = |pred: fn(&Owned) -> bool| {
        snap.fields
            .iter()
            .find(|(_, v)| pred(v))
            .map(|(n, _)| n.to_string())
    };
    let attr = |k: &str| vtu.point_data_attrs.get(k).cloned();
    if attr("Scalars") != first(|v| matches!(v, Owned::Scalar(_)))
        || attr("Vectors") != first(|v| matches!(v, Owned::Vector(_)))
    {
        return Err(ctx(&format!(
            "active attributes {:?}",
            vtu.point_data_attrs
        )));
    }

    // Points and one vertex cell per point.
    let p = vtu.array(Section::Points, "Points")?;
    if p.vtk_type != "Float64" || p.components != 3 {
        return Err(ctx("Points not Float64 x3"));
    }
    same(
        "Points",
        &p.values,
        &Values::F64(snap.points.as_flattened().to_vec()),
    )?;
    if vtu.names(Section::Cells) != ["connectivity", "offsets", "types"] {
        return Err(ctx(&format!("cells {:?}", vtu.names(Section::Cells))));
    }
    let n64 = n as i64;
    same(
        "connectivity",
        &vtu.array(Section::Cells, "connectivity")?.values,
        &Values::I64((0..n64).collect()),
    )?;
    same(
        "offsets",
        &vtu.array(Section::Cells, "offsets")?.values,
        &Values::I64((1..=n64).collect()),
    )?;
    same(
        "types",
        &vtu.array(Section::Cells, "types")?.values,
        &Values::U8(vec![1; n]),
    )?;

    // The file's own time.
    let fd = vtu.names(Section::FieldData);
    if with_time {
        if fd != ["TimeValue"] {
            return Err(ctx(&format!("field data {fd:?}")));
        }
        same(
            "TimeValue",
            &vtu.array(Section::FieldData, "TimeValue")?.values,
            &Values::F64(vec![snap.time]),
        )?;
    } else if !fd.is_empty() {
        return Err(ctx(&format!("field data {fd:?} without a time")));
    }

    check_layout(&vtu).map_err(|e| ctx(&e))?;
    Ok(vtu)
}

/// The layout every client reads right: the blocks tile the section from 0 without gaps or
/// overlap, in the reverse of the document order, end at the section's last newline, and
/// meshio's pass attaches every block to its own array; one-component arrays carry no
/// `NumberOfComponents` (meshio would return them as `(n, 1)`, VTK as `(n,)`).
fn check_layout(vtu: &reader::Vtu) -> Result<(), String> {
    for a in &vtu.arrays {
        if a.components == 1 && a.components_attr.is_some() {
            return Err(format!("{}: explicit NumberOfComponents=\"1\"", a.name));
        }
    }
    let names: Vec<String> = vtu.arrays.iter().map(|a| a.name.clone()).collect();
    let texts: Vec<String> = vtu.arrays.iter().map(|a| a.offset_text.clone()).collect();
    let offsets: Vec<usize> = vtu.arrays.iter().map(|a| a.offset).collect();
    if texts != offsets.iter().map(usize::to_string).collect::<Vec<_>>() {
        return Err(format!("offset attributes not plain decimals: {texts:?}"));
    }
    let data = meshio::data(&vtu.region);
    let bad = meshio::misread(&names, &offsets, data)?;
    if !bad.is_empty() {
        return Err(format!("meshio 5.3.5 would misread {bad:?}"));
    }
    let mut end = 0;
    for a in vtu.arrays.iter().rev() {
        if a.offset != end {
            return Err(format!(
                "{} at offset {}, expected {end} (reverse document order, no gaps)",
                a.name, a.offset
            ));
        }
        end += 8 + a.block_bytes;
    }
    if data.len() != end || !vtu.region[end..].iter().all(u8::is_ascii_whitespace) {
        return Err(format!(
            "blocks end at {end}, the section's last newline is at {} of {}",
            data.len(),
            vtu.region.len()
        ));
    }
    Ok(())
}

/// Checks that `text` is the `.pvd` time the writer must produce for `t`: the shortest
/// round-trip form (Rust's `{:?}`) of `t` rounded to 15 significant digits. Checked by its
/// properties, not by the writer's method: at most 15 significant digits, within half a unit
/// of the 15th digit of `t`, and Rust's own shortest form of the value it parses to; a `t`
/// whose shortest form already has at most 15 digits is written unchanged.
fn check_pvd_text(text: &str, t: f64) -> Result<(), String> {
    let fail = |why: &str| Err(format!("pvd time {text:?} for {t:?}: {why}"));
    let Ok(v) = text.parse::<f64>() else {
        return fail("not a number");
    };
    if format!("{v:?}") != text {
        return fail("not the shortest round-trip form of its value");
    }
    let sig = |s: &str| -> usize {
        let mant = s.split(['e', 'E']).next().unwrap_or("");
        let digits: String = mant.chars().filter(char::is_ascii_digit).collect();
        digits.trim_start_matches('0').trim_end_matches('0').len()
    };
    if sig(text) > 15 {
        return fail("more than 15 significant digits");
    }
    if sig(&format!("{t:e}")) <= 15 {
        return if v.to_bits() == t.to_bits() {
            Ok(())
        } else {
            fail("a time of at most 15 digits must be written unchanged")
        };
    }
    // Half a unit of the 15th significant digit of t.
    let exp: i32 = format!("{t:e}")
        .split_once('e')
        .and_then(|(_, e)| e.parse().ok())
        .unwrap_or(0);
    let half_unit = 0.5 * 10f64.powi(exp - 14);
    if (v - t).abs() > half_unit * (1.0 + 1e-9) {
        return fail(&format!("further than {half_unit:e} from the time"));
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Tests
// ---------------------------------------------------------------------------------------------

/// Every array of particle files (12 fields of a real run) reads back exactly under its own
/// name, for sizes that include those where blocks in document order would collide in
/// meshio (3, 6) and the empty file.
#[test]
fn particle_files_read_back_exactly_under_every_name() {
    let out = OutDir::new("particles");
    for n in [0, 1, 3, 6, 7, 100] {
        let snap = particle_snapshot(1, n);
        // The fixture itself must give every field values of its own.
        for (a, (name_a, va)) in snap.fields.iter().enumerate() {
            let bits_a = va.expected().bits();
            for (name_b, vb) in &snap.fields[a + 1..] {
                let bits_b = vb.expected().bits();
                assert!(
                    bits_a.iter().all(|x| !bits_b.contains(x)),
                    "fixture fields {name_a} and {name_b} share values"
                );
            }
        }
        let path = out.path.join(format!("particles_n{n}.vtu"));
        snap.write(&path);
        let vtu = check_file(&path, &snap, true).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(vtu.names(Section::PointData), PARTICLE_FIELDS);
    }
    out.done();
}

/// Every array of wall files (two vectors, a scalar, an int; 3-D points) reads back exactly.
#[test]
fn wall_files_read_back_exactly_under_every_name() {
    let out = OutDir::new("walls");
    for n in [1, 4, 5, 1458] {
        let snap = wall_snapshot(n);
        let path = out.path.join(format!("walls_n{n}.vtu"));
        snap.write(&path);
        let vtu = check_file(&path, &snap, true).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(vtu.names(Section::PointData), WALL_FIELDS);
    }
    out.done();
}

/// A file without a time (`write_vtu`) has no FieldData; its blocks pass meshio's pass for
/// every size up to 60 (in document order every multiple of 3 collided).
#[test]
fn files_without_time_read_back_exactly() {
    let out = OutDir::new("no_time");
    for n in 0..=60 {
        let snap = particle_snapshot(2, n);
        let path = out.path.join(format!("particles_n{n}.vtu"));
        write_vtu(&path, &snap.points, &snap.fields()).expect("write vtu");
        check_file(&path, &snap, false).unwrap_or_else(|e| panic!("{e}"));
        if !out.keep || n > 7 {
            std::fs::remove_file(&path).ok();
        }
    }
    out.done();
}

/// meshio's pass finds every array's own block for every particle and wall file size up to
/// 300 and some larger ones, with and without a time.
#[test]
fn meshio_pass_finds_every_array_for_all_sizes() {
    let mut buf = Vec::new();
    for n in (0..=300).chain([1000, 1458, 3200, 4096, 10_007]) {
        for snap in [particle_snapshot(0, n), wall_snapshot(n)] {
            for time in [Some(snap.time), None] {
                buf.clear();
                rheosph_engine::io::vtk::encode_vtu(&mut buf, time, &snap.points, &snap.fields())
                    .expect("encode");
                let vtu = reader::parse_vtu(&buf).unwrap_or_else(|e| panic!("n={n}: {e}"));
                check_layout(&vtu).unwrap_or_else(|e| panic!("n={n} time={time:?}: {e}"));
            }
        }
    }
}

/// The emulation of meshio reproduces what meshio 5.3.5 did to the files written before
/// (blocks in the order TimeValue, Points, fields, cells; issue 17): `pressure` and
/// `gamma_dot` swapped, for any particle count. And blocks in document order collide at 3
/// particles. So the emulation can fail, and the layout check rests on it.
#[test]
fn meshio_emulation_reproduces_the_old_swap() {
    // Names in document order and payload sizes for n points.
    let layout = |n: usize| -> Vec<(&str, usize)> {
        let mut v = vec![("TimeValue", 8), ("velocity", 24 * n)];
        v.extend(PARTICLE_FIELDS[1..10].iter().map(|f| (*f, 8 * n)));
        v.extend([("failed", 4 * n), ("id", 4 * n), ("Points", 24 * n)]);
        v.extend([("connectivity", 8 * n), ("offsets", 8 * n), ("types", n)]);
        v
    };
    // Builds the raw section for blocks in `order` (indices in document order).
    let build = |arrays: &[(&str, usize)], order: &[usize]| -> (Vec<usize>, Vec<u8>) {
        let mut offsets = vec![0; arrays.len()];
        let mut data = Vec::new();
        for &k in order {
            offsets[k] = data.len();
            data.extend((arrays[k].1 as u64).to_le_bytes());
            data.extend(std::iter::repeat_n(0xA5u8, arrays[k].1));
        }
        (offsets, data)
    };
    for n in [7, 100, 3200] {
        let a = layout(n);
        let names: Vec<String> = a.iter().map(|(s, _)| s.to_string()).collect();
        // Document order: TimeValue 0, fields 1..=12, Points 13, cells 14..=16.
        let mut old: Vec<usize> = vec![0, 13];
        old.extend(1..=12);
        old.extend([14, 15, 16]);
        let (offsets, data) = build(&a, &old);
        let bad = meshio::misread(&names, &offsets, &data).expect("meshio pass");
        assert!(
            bad.contains(&"pressure".to_string()) && bad.contains(&"gamma_dot".to_string()),
            "n={n}: {bad:?}"
        );
        let reversed: Vec<usize> = (0..a.len()).rev().collect();
        let (offsets, data) = build(&a, &reversed);
        assert_eq!(meshio::misread(&names, &offsets, &data), Ok(vec![]));
    }
    let a = layout(3);
    let names: Vec<String> = a.iter().map(|(s, _)| s.to_string()).collect();
    let (offsets, data) = build(&a, &(0..a.len()).collect::<Vec<_>>());
    let bad = meshio::misread(&names, &offsets, &data).expect("meshio pass");
    assert!(!bad.is_empty(), "document order at n=3 should collide");
}

/// The `.pvd` lists the snapshots with times that read back as the shortest round-trip form
/// of the time rounded to 15 significant digits (a time summed from steps, like the output
/// times of a run, is written as the decimal it approximates), and each `.vtu` keeps the
/// exact time as `TimeValue`.
#[test]
fn pvd_times_and_files_read_back() {
    let out = OutDir::new("series");
    let mut series = PvdSeries::new();
    let mut t = 0.0f64;
    let mut snaps = Vec::new();
    for k in 0..80 {
        let mut snap = particle_snapshot(k % 3, 5);
        snap.time = t;
        let name = format!("particles/particles_{k:06}.vtu");
        std::fs::create_dir_all(out.path.join("particles")).expect("mkdir");
        snap.write(&out.path.join(&name));
        series.push(t, &name);
        snaps.push((snap, name));
        t += 0.0025;
    }
    let pvd = out.path.join("particles.pvd");
    series.write(&pvd).expect("write pvd");

    let text = std::fs::read_to_string(&pvd).expect("read pvd");
    let entries = reader::parse_pvd(&text).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(entries.len(), snaps.len());
    let mut prev = f64::NEG_INFINITY;
    for (e, (snap, name)) in entries.iter().zip(&snaps) {
        assert_eq!(&e.file, name);
        check_pvd_text(&e.text, snap.time).unwrap_or_else(|err| panic!("{err}"));
        assert!(
            e.time > prev,
            "times must increase: {} after {prev}",
            e.text
        );
        prev = e.time;
        check_file(&out.path.join(&e.file), snap, true).unwrap_or_else(|err| panic!("{err}"));
    }
    // The sums the run produces, written as the decimals they approximate.
    assert_eq!(entries[60].text, "0.15");
    assert_eq!(format!("{:?}", snaps[60].0.time), "0.15000000000000008");
    assert_eq!(entries[11].text, "0.0275");
    assert_eq!(entries[0].text, "0.0");
    out.done();
}

/// The files of a short real run read back: the particle fields of its model (water: no
/// `sigma_n`, `tau_f_star`, `theta`, `failed`) and 4 wall fields under their names, finite
/// values, one vertex per particle, the layout check, and `.pvd` times matching each file's
/// `TimeValue`. Its `timeseries.csv` has empty Fig. 12 means in the `t = 0` row (nothing
/// moves yet) and numbers once the water moves.
#[test]
fn real_run_files_read_back() {
    let out = OutDir::new("run");
    let case =
        Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../..")).join("cases/dam_break_2d.toml");
    let opts = rheosph_engine::run::RunOptions {
        out_dir: out.path.clone(),
        end_time_s: Some(0.005),
        ..Default::default()
    };
    rheosph_engine::run::run_file(&case, &opts)
        .unwrap_or_else(|e| panic!("rheosph run failed: {e}"));
    let water: Vec<&str> = PARTICLE_FIELDS
        .iter()
        .copied()
        .filter(|f| !["sigma_n", "tau_f_star", "theta", "failed"].contains(f))
        .collect();
    let ts = std::fs::read_to_string(out.path.join("timeseries.csv")).expect("timeseries");
    let mut lines = ts.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    for col in ["mean_tau_f_star_Pa", "mean_eta_t_Pa_s"] {
        let k = header.iter().position(|h| *h == col).expect("column");
        assert_eq!(rows[0][k], "", "{col} at t = 0: {:?}", rows[0]);
        let last = rows.last().expect("rows");
        assert!(last[k].parse::<f64>().is_ok(), "{col}: {last:?}");
        assert!(rows.iter().all(|r| r.len() == header.len()));
    }
    for (pvd, fields) in [
        ("particles.pvd", &water[..]),
        ("walls.pvd", &WALL_FIELDS[..]),
    ] {
        let text = std::fs::read_to_string(out.path.join(pvd)).expect("read pvd");
        let entries = reader::parse_pvd(&text).unwrap_or_else(|e| panic!("{pvd}: {e}"));
        assert!(!entries.is_empty(), "{pvd} lists no files");
        for e in &entries {
            let path = out.path.join(&e.file);
            let bytes = std::fs::read(&path).expect("read vtu");
            let vtu = reader::parse_vtu(&bytes).unwrap_or_else(|err| panic!("{}: {err}", e.file));
            assert!(vtu.n_points > 0, "{}", e.file);
            assert_eq!(vtu.names(Section::PointData), fields, "{}", e.file);
            for a in &vtu.arrays {
                if let Values::F64(v) = &a.values {
                    assert!(
                        v.iter().all(|x| x.is_finite()),
                        "{}: {} not finite",
                        e.file,
                        a.name
                    );
                }
            }
            let Values::F64(tv) = &vtu
                .array(Section::FieldData, "TimeValue")
                .expect("time")
                .values
            else {
                panic!("TimeValue not Float64");
            };
            check_pvd_text(&e.text, tv[0]).unwrap_or_else(|err| panic!("{}: {err}", e.file));
            let n = vtu.n_points as i64;
            assert_eq!(
                vtu.array(Section::Cells, "connectivity")
                    .expect("conn")
                    .values,
                Values::I64((0..n).collect())
            );
            check_layout(&vtu).unwrap_or_else(|err| panic!("{}: {err}", e.file));
        }
    }
    out.done();
}

/// The reader is a real check: it rejects broken files and files that differ from what was
/// written.
#[test]
fn reader_rejects_broken_files() {
    let snap = particle_snapshot(1, 4);
    let mut good = Vec::new();
    rheosph_engine::io::vtk::encode_vtu(&mut good, Some(snap.time), &snap.points, &snap.fields())
        .expect("encode");
    assert!(reader::parse_vtu(&good).is_ok());
    let text = |b: &[u8]| String::from_utf8_lossy(b).into_owned();
    let replaced = |from: &str, to: &str| -> Vec<u8> {
        let head_len = good
            .windows(3)
            .position(|w| w == b"  _")
            .expect("underscore");
        let head = text(&good[..head_len]).replacen(from, to, 1);
        assert_ne!(head, text(&good[..head_len]), "{from} not in the header");
        let mut v = head.into_bytes();
        v.extend_from_slice(&good[head_len..]);
        v
    };
    let cases: Vec<(&str, Vec<u8>)> = vec![
        ("truncated", good[..good.len() - 200].to_vec()),
        ("no closing tags", good[..good.len() - 12].to_vec()),
        ("big endian", replaced("LittleEndian", "BigEndian")),
        (
            "UInt32 header",
            replaced("header_type=\"UInt64\"", "header_type=\"UInt32\""),
        ),
        (
            "base64",
            replaced("encoding=\"raw\"", "encoding=\"base64\""),
        ),
        (
            "point count",
            replaced("NumberOfPoints=\"4\"", "NumberOfPoints=\"5\""),
        ),
        (
            "offset past the end",
            replaced("offset=\"0\"", "offset=\"999999\""),
        ),
        (
            "duplicate name",
            replaced("Name=\"density\"", "Name=\"pressure\""),
        ),
        ("unclosed tag", replaced("</PointData>", "")),
        ("unknown type", replaced("type=\"Int32\"", "type=\"Int16\"")),
    ];
    for (what, bytes) in &cases {
        assert!(reader::parse_vtu(bytes).is_err(), "{what}: accepted");
    }

    // A file whose arrays swap names parses but fails the comparison with what was written.
    let swapped = {
        let a = replaced("Name=\"pressure\"", "Name=\"tmp\"");
        let head_len = a.windows(3).position(|w| w == b"  _").expect("underscore");
        let head = text(&a[..head_len])
            .replacen("Name=\"gamma_dot\"", "Name=\"pressure\"", 1)
            .replacen("Name=\"tmp\"", "Name=\"gamma_dot\"", 1);
        let mut v = head.into_bytes();
        v.extend_from_slice(&a[head_len..]);
        v
    };
    let dir = OutDir::new("rejects");
    let path = dir.path.join("swapped.vtu");
    std::fs::write(&path, &swapped).expect("write");
    let err = check_file(&path, &snap, true).expect_err("swapped names must fail");
    assert!(err.contains("the values written as \"gamma_dot\""), "{err}");
    // A changed value fails too.
    let mut changed = snap.fields.clone();
    if let Owned::Scalar(v) = &mut changed[2].1 {
        v[3] = f64::from_bits(v[3].to_bits() + 1);
    }
    let other = Snapshot {
        time: snap.time,
        points: snap.points.clone(),
        fields: changed,
    };
    std::fs::write(&path, &good).expect("write");
    assert!(check_file(&path, &other, true).is_err());
    assert!(check_file(&path, &snap, true).is_ok());
    std::fs::remove_file(&path).ok();
    dir.done();

    // PVD: a broken collection is rejected.
    for bad in [
        "<VTKFile type=\"UnstructuredGrid\"><Collection/></VTKFile>",
        "<VTKFile type=\"Collection\"><Collection><DataSet timestep=\"x\" file=\"a\"/></Collection></VTKFile>",
        "<VTKFile type=\"Collection\"><Collection><DataSet file=\"a\"/></Collection></VTKFile>",
        "<VTKFile type=\"Collection\"><Collection><DataSet timestep=\"1\" file=\"a\"/></VTKFile>",
    ] {
        assert!(reader::parse_pvd(bad).is_err(), "accepted {bad}");
    }
}
