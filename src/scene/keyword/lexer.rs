//! The keyword-deck tokenizer: lines from the deck and its `*INCLUDE`s, grouped into
//! keyword blocks, and cards split into fields that remember their file, line and column.
//!
//! Format rules (LS-DYNA keyword format): `$` in column 1 starts a comment; `*` in column 1
//! starts a keyword; a card line with a comma is free format (fields in order, a blank field
//! takes the default), otherwise fields are fixed columns — 10 wide, with the per-card
//! exceptions of [`Layout`]. `*KEYWORD LONG=Y` makes every field 20 wide, `*KEYWORD I10=Y`
//! widens the id fields of `*NODE` and `*ELEMENT_SPH` to 10; a keyword suffix `+` asks for the
//! long format for that keyword only, `-` for the standard one, `%` for I10.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::rc::Rc;

use crate::error::{Error, Result};

/// A place in a deck, 1-based.
#[derive(Clone, Debug)]
pub struct Loc {
    pub file: Rc<str>,
    pub line: usize,
    pub col: usize,
}

impl std::fmt::Display for Loc {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}:{}", self.file, self.line, self.col)
    }
}

/// A deck error at `loc`: exit code 2, the message names file:line:column.
pub fn error(loc: &Loc, message: impl Into<String>) -> Error {
    Error::Input {
        file: loc.to_string(),
        message: message.into(),
    }
}

/// Field widths in force for a keyword.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Width {
    Standard,
    I10,
    Long,
}

/// A card's column layout.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Layout {
    /// Eight fields of 10 (20 in the long format).
    Standard,
    /// `*NODE`: I8, 3E16, 2I8 (I10: I10, 3E16, 2I10; long: 6 x 20).
    Node,
    /// `*ELEMENT_SPH`: I8, I8, E16, I8 (I10: I10, I10, E16, I10; long: 4 x 20).
    ElementSph,
    /// `*DEFINE_CURVE` points: 2E20 in every format.
    CurvePoint,
    /// A title or heading: the whole line (80 columns) as text.
    Text,
    /// An `_ID` card: I10 id, A70 heading (long: I20, A80).
    IdHeading,
}

impl Layout {
    fn widths(self, w: Width) -> &'static [usize] {
        match (self, w) {
            (Layout::Standard, Width::Long) => &[20; 8],
            (Layout::Standard, _) => &[10; 8],
            (Layout::Node, Width::Standard) => &[8, 16, 16, 16, 8, 8],
            (Layout::Node, Width::I10) => &[10, 16, 16, 16, 10, 10],
            (Layout::Node, Width::Long) => &[20; 6],
            (Layout::ElementSph, Width::Standard) => &[8, 8, 16, 8],
            (Layout::ElementSph, Width::I10) => &[10, 10, 16, 10],
            (Layout::ElementSph, Width::Long) => &[20; 4],
            (Layout::CurvePoint, _) => &[20, 20],
            (Layout::Text, _) => &[80],
            (Layout::IdHeading, Width::Long) => &[20, 80],
            (Layout::IdHeading, _) => &[10, 70],
        }
    }
}

/// One line of a deck.
#[derive(Clone, Debug)]
pub struct Line {
    pub file: Rc<str>,
    pub no: usize,
    pub text: String,
}

impl Line {
    pub fn loc(&self, col: usize) -> Loc {
        Loc {
            file: self.file.clone(),
            line: self.no,
            col,
        }
    }
}

/// A keyword and its card lines.
#[derive(Clone, Debug)]
pub struct Block {
    /// Upper case, without the `*`, the format suffix and anything after a blank.
    pub keyword: String,
    pub at: Loc,
    pub width: Width,
    pub cards: Vec<Line>,
}

/// Read a deck and its includes into keyword blocks, in order.
pub fn read(path: &Path) -> Result<Vec<Block>> {
    let mut out = Vec::new();
    let mut width = Width::Standard;
    read_file(path, None, 0, &mut width, &mut out)?;
    Ok(out)
}

fn read_file(
    path: &Path,
    from: Option<&Loc>,
    depth: usize,
    width: &mut Width,
    out: &mut Vec<Block>,
) -> Result<()> {
    let text = std::fs::read_to_string(path).map_err(|e| match from {
        Some(loc) => error(
            loc,
            format!("*INCLUDE: cannot read {}: {e}", path.display()),
        ),
        None => Error::SceneRead {
            path: path.to_path_buf(),
            source: e,
        },
    })?;
    let file: Rc<str> = Rc::from(path.display().to_string());
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let mut lines = text.lines().enumerate().map(|(i, t)| Line {
        file: file.clone(),
        no: i + 1,
        text: t.trim_end_matches('\r').to_string(),
    });
    let mut current: Option<Block> = None;
    while let Some(line) = lines.next() {
        if line.text.starts_with('$') {
            continue;
        }
        if !line.text.starts_with('*') {
            match &mut current {
                Some(b) => b.cards.push(line),
                None if line.text.trim().is_empty() => {}
                None => {
                    return Err(error(
                        &line.loc(1),
                        "a card before any keyword (keywords start with `*` in column 1)",
                    ))
                }
            }
            continue;
        }
        out.extend(current.take());
        let (keyword, suffix, options) = split_keyword(&line.text);
        let at = line.loc(1);
        match keyword.as_str() {
            // The end of this file (an included file's `*END` ends only that file).
            "END" => return Ok(()),
            "KEYWORD" => {
                for opt in options.split_whitespace() {
                    match opt.to_ascii_uppercase().as_str() {
                        "LONG=Y" => *width = Width::Long,
                        "LONG=S" | "LONG=N" => *width = Width::Standard,
                        "I10=Y" => *width = Width::I10,
                        _ => {}
                    }
                }
                continue;
            }
            "INCLUDE" => {
                let name = lines
                    .by_ref()
                    .find(|l| !l.text.starts_with('$') && !l.text.trim().is_empty())
                    .ok_or_else(|| error(&at, "*INCLUDE: the file name card is missing"))?;
                if name.text.starts_with('*') {
                    return Err(error(&name.loc(1), "*INCLUDE: expected a file name card"));
                }
                if depth >= 16 {
                    return Err(error(&at, "*INCLUDE: nested more than 16 deep (a loop?)"));
                }
                let p = PathBuf::from(name.text.trim());
                let p = if p.is_absolute() { p } else { dir.join(p) };
                let mut inner = *width;
                read_file(&p, Some(&name.loc(1)), depth + 1, &mut inner, out)?;
                continue;
            }
            _ => {}
        }
        let w = match suffix {
            Some('+') => Width::Long,
            Some('-') => Width::Standard,
            Some('%') => Width::I10,
            _ => *width,
        };
        current = Some(Block {
            keyword,
            at,
            width: w,
            cards: Vec::new(),
        });
    }
    out.extend(current.take());
    Ok(())
}

/// `*NODE %` -> ("NODE", Some('%'), ""); `*KEYWORD LONG=Y` -> ("KEYWORD", None, "LONG=Y").
fn split_keyword(text: &str) -> (String, Option<char>, String) {
    let body = &text[1..];
    let (head, rest) = match body.find(char::is_whitespace) {
        Some(i) => (&body[..i], body[i..].trim()),
        None => (body, ""),
    };
    let mut name = head.to_ascii_uppercase();
    let mut suffix = None;
    if let Some(c) = name.chars().last().filter(|c| matches!(c, '+' | '-' | '%')) {
        name.pop();
        suffix = Some(c);
    }
    if suffix.is_none() && matches!(rest, "+" | "-" | "%") {
        suffix = rest.chars().next();
        return (name, suffix, String::new());
    }
    (name, suffix, rest.to_string())
}

/// `*PARAMETER` values.
#[derive(Clone, Debug)]
pub enum Param {
    Real(f64),
    Int(i64),
    Text(String),
}

pub type Params = HashMap<String, Param>;

/// One field of a card.
#[derive(Clone, Debug)]
pub struct Field {
    pub col: usize,
    pub text: String,
}

/// A card split into fields.
#[derive(Clone, Debug)]
pub struct Card {
    pub line: Line,
    pub fields: Vec<Field>,
    /// The keyword, for messages.
    pub keyword: String,
}

/// Split a card line by the layout (or by commas when it has any). A tab in a fixed-column
/// card would shift every column after it: an error at the tab.
pub fn split(line: &Line, layout: Layout, width: Width, keyword: &str) -> Result<Card> {
    if layout != Layout::Text && !line.text.contains(',') {
        if let Some(i) = line.text.chars().position(|c| c == '\t') {
            return Err(error(
                &line.loc(i + 1),
                format!(
                    "*{keyword}: a tab in a fixed-column card; use spaces, or commas (free format)"
                ),
            ));
        }
    }
    let text = &line.text;
    let mut fields = Vec::new();
    if layout == Layout::Text {
        fields.push(Field {
            col: 1,
            text: text.trim().to_string(),
        });
    } else if text.contains(',') {
        let mut col = 1;
        for piece in text.split(',') {
            fields.push(Field {
                col,
                text: piece.trim().to_string(),
            });
            col += piece.chars().count() + 1;
        }
    } else {
        let chars: Vec<char> = text.chars().collect();
        let mut start = 0;
        for &w in layout.widths(width) {
            let end = (start + w).min(chars.len());
            let piece: String = if start < chars.len() {
                chars[start..end].iter().collect()
            } else {
                String::new()
            };
            fields.push(Field {
                col: start + 1,
                text: piece.trim().to_string(),
            });
            start += w;
        }
    }
    Ok(Card {
        line: line.clone(),
        fields,
        keyword: keyword.to_string(),
    })
}

impl Card {
    pub fn is_blank(&self) -> bool {
        self.fields.iter().all(|f| f.text.is_empty())
    }

    pub fn loc(&self, i: usize) -> Loc {
        let col = self
            .fields
            .get(i)
            .map(|f| f.col)
            .unwrap_or_else(|| self.line.text.chars().count() + 1);
        self.line.loc(col)
    }

    fn err(&self, i: usize, name: &str, message: impl std::fmt::Display) -> Error {
        error(
            &self.loc(i),
            format!("*{} field {name}: {message}", self.keyword),
        )
    }

    /// Field text with `&name` parameters replaced; `None` when blank.
    fn resolved(&self, i: usize, name: &str, params: &Params) -> Result<Option<Param>> {
        let Some(f) = self.fields.get(i) else {
            return Ok(None);
        };
        let t = f.text.as_str();
        if t.is_empty() {
            return Ok(None);
        }
        let (neg, pname) = if let Some(p) = t.strip_prefix("-&") {
            (true, p)
        } else if let Some(p) = t.strip_prefix('&') {
            (false, p)
        } else {
            return Ok(Some(Param::Text(t.to_string())));
        };
        let value = params
            .get(&pname.trim().to_ascii_uppercase())
            .ok_or_else(|| {
                self.err(
                    i,
                    name,
                    format!("parameter &{pname} is not defined (by a *PARAMETER card above)"),
                )
            })?;
        Ok(Some(match (value, neg) {
            (Param::Real(v), true) => Param::Real(-v),
            (Param::Int(v), true) => Param::Int(-v),
            (Param::Text(_), true) => {
                return Err(self.err(
                    i,
                    name,
                    format!("cannot negate the text parameter &{pname}"),
                ))
            }
            (v, false) => v.clone(),
        }))
    }

    /// A real field (Fortran forms `1.5-3`, `1.0D+2` accepted); blank gives `default`.
    pub fn real(&self, i: usize, name: &str, default: f64, params: &Params) -> Result<f64> {
        match self.resolved(i, name, params)? {
            None => Ok(default),
            Some(Param::Real(v)) => Ok(v),
            Some(Param::Int(v)) => Ok(v as f64),
            Some(Param::Text(t)) => {
                fortran_real(&t).ok_or_else(|| self.err(i, name, format!("not a number: \"{t}\"")))
            }
        }
    }

    /// An integer field; blank gives `default`.
    pub fn int(&self, i: usize, name: &str, default: i64, params: &Params) -> Result<i64> {
        match self.resolved(i, name, params)? {
            None => Ok(default),
            Some(Param::Int(v)) => Ok(v),
            Some(Param::Real(v)) if v.fract() == 0.0 && v.abs() < 9e15 => Ok(v as i64),
            Some(Param::Real(v)) => Err(self.err(i, name, format!("expected an integer, got {v}"))),
            Some(Param::Text(t)) => t
                .parse::<i64>()
                .map_err(|_| self.err(i, name, format!("expected an integer, got \"{t}\""))),
        }
    }

    /// An id field: an integer > 0.
    pub fn id(&self, i: usize, name: &str, params: &Params) -> Result<i64> {
        let v = self.int(i, name, 0, params)?;
        if v <= 0 {
            return Err(self.err(i, name, format!("must be an id > 0, got {v}")));
        }
        Ok(v)
    }

    /// A text field (parameters of any type give their text).
    pub fn text(&self, i: usize) -> String {
        self.fields
            .get(i)
            .map(|f| f.text.clone())
            .unwrap_or_default()
    }

    /// An error about field `i`.
    pub fn bad(&self, i: usize, name: &str, message: impl std::fmt::Display) -> Error {
        self.err(i, name, message)
    }
}

/// A Fortran real: `1.5`, `1.5e-3`, `1.5-3` (exponent without the letter), `1.0D+2`.
pub fn fortran_real(s: &str) -> Option<f64> {
    let t = s.trim();
    if t.is_empty()
        || !t
            .chars()
            .all(|c| c.is_ascii_digit() || matches!(c, '.' | '+' | '-' | 'e' | 'E' | 'd' | 'D'))
    {
        return None;
    }
    let mut t = t.replace(['d', 'D'], "e");
    if !t.contains(['e', 'E']) {
        // A sign after a digit or point starts the exponent.
        let b = t.as_bytes();
        if let Some(k) = (1..b.len()).find(|&k| {
            matches!(b[k], b'+' | b'-') && (b[k - 1].is_ascii_digit() || b[k - 1] == b'.')
        }) {
            t.insert(k, 'e');
        }
    }
    t.parse::<f64>().ok().filter(|v| v.is_finite())
}

#[cfg(test)]
mod tests {
    use super::fortran_real;

    #[test]
    fn fortran_numbers() {
        assert_eq!(fortran_real("1.5-3"), Some(1.5e-3));
        assert_eq!(fortran_real("1.0D+2"), Some(100.0));
        assert_eq!(fortran_real("1.0d2"), Some(100.0));
        assert_eq!(fortran_real("-2.5+1"), Some(-25.0));
        assert_eq!(fortran_real(".5"), Some(0.5));
        assert_eq!(fortran_real("7"), Some(7.0));
        assert_eq!(fortran_real("1.e5"), Some(1e5));
        assert_eq!(fortran_real("1.5.3"), None);
        assert_eq!(fortran_real("inf"), None);
        assert_eq!(fortran_real("1e999"), None);
        assert_eq!(fortran_real("abc"), None);
    }
}
