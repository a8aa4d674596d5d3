//! The object description language of PDS3 labels (ODL), and the parameter value language of
//! ISIS3 cube labels (PVL), which shares its syntax: a tree of `KEY = VALUE` statements inside
//! `OBJECT = NAME ... END_OBJECT` and `GROUP = NAME ... END_GROUP` blocks, ended by `END`.
//!
//! Values are numbers (integers, reals, based integers such as `16#FF7FFFFB#`) with an optional
//! unit (`1.0 <METERS/PIXEL>`), quoted text (`"..."`, which may span lines), symbols (`'...'`
//! or bare words such as `PC_REAL` or `2007-01-01T00:00:00`), and sequences `(a, b)` or sets
//! `{a, b}`, possibly nested. Comments are `/* ... */`, and `#` to the end of the line where a
//! statement or value could start (PVL). Names compare case-insensitively, as both standards say.
//!
//! A parse error names the line and what was expected; the parser never panics and never reads
//! past the `END` statement (the data that follows an attached label is never looked at).

use std::fmt;

/// A value of a label statement.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// A number: integer, real or based integer, with its unit (the text between `<` and `>`).
    Number {
        /// The value as f64 (a based integer's value too).
        value: f64,
        /// The exact value when the text is an integer or a based integer.
        integer: Option<i128>,
        /// The radix of a based integer (`16` for `16#FF#`), `None` for decimal numbers.
        radix: Option<u32>,
        /// The unit, as written.
        unit: Option<String>,
    },
    /// Quoted text, without its quotes, line breaks and the spaces around them joined to one
    /// space.
    Text(String),
    /// A symbol: a bare word or a single-quoted literal.
    Symbol(String),
    /// A sequence `(a, b, ...)` or a set `{a, b, ...}`.
    List(Vec<Value>),
}

impl Value {
    /// The text of a quoted string or a symbol.
    #[must_use]
    pub fn as_str(&self) -> Option<&str> {
        match self {
            Self::Text(s) | Self::Symbol(s) => Some(s),
            _ => None,
        }
    }

    /// The number, with its unit.
    #[must_use]
    pub fn as_number(&self) -> Option<(f64, Option<&str>)> {
        match self {
            Self::Number { value, unit, .. } => Some((*value, unit.as_deref())),
            _ => None,
        }
    }
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Number { value, integer, radix, unit } => {
                match (integer, radix) {
                    (Some(i), Some(r)) if *r == 16 => write!(f, "16#{i:X}#")?,
                    (Some(i), Some(r)) if *r == 2 => write!(f, "2#{i:b}#")?,
                    (Some(i), Some(r)) if *r == 8 => write!(f, "8#{i:o}#")?,
                    (Some(i), _) => write!(f, "{i}")?,
                    (None, _) => write!(f, "{value}")?,
                }
                if let Some(u) = unit {
                    write!(f, " <{u}>")?;
                }
                Ok(())
            }
            Self::Text(s) => write!(f, "\"{s}\""),
            Self::Symbol(s) => f.write_str(s),
            Self::List(items) => {
                f.write_str("(")?;
                for (i, v) in items.iter().enumerate() {
                    if i > 0 {
                        f.write_str(", ")?;
                    }
                    write!(f, "{v}")?;
                }
                f.write_str(")")
            }
        }
    }
}

/// A statement of a label: an attribute or a block.
#[derive(Clone, Debug, PartialEq)]
pub enum Item {
    /// `KEY = VALUE`, on a line (1-based).
    Attribute {
        /// The key, as written (`^IMAGE` keeps its caret).
        key: String,
        /// The value.
        value: Value,
        /// The line of the key.
        line: usize,
    },
    /// `OBJECT = NAME ... END_OBJECT` or `GROUP = NAME ... END_GROUP`.
    Block(Block),
}

/// An `OBJECT` or a `GROUP` and the statements inside it.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Block {
    /// `OBJECT` or `GROUP` (upper case); empty for the whole label.
    pub kind: String,
    /// The name after `OBJECT =` or `GROUP =`.
    pub name: String,
    /// The line of the `OBJECT` or `GROUP` statement.
    pub line: usize,
    /// The statements inside.
    pub items: Vec<Item>,
}

impl Block {
    /// The value and line of attribute `key` directly in this block (not in nested blocks).
    #[must_use]
    pub fn get(&self, key: &str) -> Option<(&Value, usize)> {
        self.items.iter().find_map(|i| match i {
            Item::Attribute { key: k, value, line } if k.eq_ignore_ascii_case(key) => {
                Some((value, *line))
            }
            _ => None,
        })
    }

    /// The first block named `name` (an object or a group) directly in this block.
    #[must_use]
    pub fn block(&self, name: &str) -> Option<&Block> {
        self.blocks().find(|b| b.name.eq_ignore_ascii_case(name))
    }

    /// The blocks directly in this block.
    pub fn blocks(&self) -> impl Iterator<Item = &Block> {
        self.items.iter().filter_map(|i| match i {
            Item::Block(b) => Some(b),
            Item::Attribute { .. } => None,
        })
    }
}

/// Why a label could not be parsed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("label line {line}: {syntax}")]
pub struct ParseError {
    /// The line, 1-based.
    pub line: usize,
    /// What was found, and what was expected.
    pub syntax: Syntax,
}

/// What a label breaks of the ODL syntax ([`ParseError`]).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Syntax {
    /// The bytes end before an `END` statement.
    #[error("the label ends without an END statement (is this a PDS3 or ISIS3 label?)")]
    NoEnd,
    /// A statement starts with something other than a keyword.
    #[error("expected a keyword, found '{}'", .0.escape_default())]
    NotAKeyword(char),
    /// `END` while a block is still open.
    #[error("END comes before the block opened on line {open} is closed")]
    EndInBlock {
        /// The line of the open block.
        open: usize,
    },
    /// A keyword without its `=`.
    #[error("expected '=' after '{0}'")]
    NoEquals(String),
    /// Blocks nested deeper than [`MAX_DEPTH`].
    #[error("blocks nest deeper than {MAX_DEPTH} levels")]
    BlocksTooDeep,
    /// `END_OBJECT` or `END_GROUP` with no block open.
    #[error("END_{kind} without an open {kind}")]
    NothingToClose {
        /// `OBJECT` or `GROUP`.
        kind: String,
    },
    /// `END_OBJECT` closing a `GROUP`, or the reverse.
    #[error("END_{kind} closes the {open} {name} opened on line {line}; expected END_{open}")]
    WrongEnd {
        /// The kind the `END_` names.
        kind: String,
        /// The kind of the open block.
        open: String,
        /// Its name.
        name: String,
        /// Its line.
        line: usize,
    },
    /// `END_OBJECT = NAME` closing a block of another name.
    #[error("END_{kind} = {closing} closes the {kind} {name} opened on line {line}")]
    WrongName {
        /// `OBJECT` or `GROUP`.
        kind: String,
        /// The name the `END_` gives.
        closing: String,
        /// The open block's name.
        name: String,
        /// Its line.
        line: usize,
    },
    /// A `/*` comment without its `*/`.
    #[error("a comment '/*' is never closed by '*/'")]
    OpenComment,
    /// A block whose name is a value other than text.
    #[error("{0} needs a name")]
    NoName(String),
    /// A block keyword with nothing after its `=`.
    #[error("{0} = needs a name")]
    NoNameAfterEquals(String),
    /// Lists nested deeper than [`MAX_DEPTH`] in the value of a key.
    #[error("{0}: lists nest deeper than {MAX_DEPTH} levels")]
    ListsTooDeep(String),
    /// A key whose `=` ends the label.
    #[error("{0} = has no value before the end of the label")]
    ValueAtEnd(String),
    /// A list item followed by neither `,` nor the list's closing bracket.
    #[error("{key}: expected ',' or '{close}' in the list opened on line {open}")]
    ListSeparator {
        /// The key.
        key: String,
        /// `)` or `}`.
        close: char,
        /// The list's line.
        open: usize,
    },
    /// A quoted text without its closing `"`.
    #[error("{0}: the quoted text is never closed")]
    OpenText(String),
    /// A symbol without its closing `'`.
    #[error("{0}: the symbol '...' is never closed")]
    OpenSymbol(String),
    /// A key whose value starts with something no value starts with.
    #[error("{key} = has no value: found '{}'", .found.escape_default())]
    NoValue {
        /// The key.
        key: String,
        /// What follows its `=`.
        found: char,
    },
    /// A based integer `radix#digits` without its closing `#`.
    #[error("{key}: the based integer {radix}#{digits} has no '#'")]
    OpenBasedInteger {
        /// The key.
        key: String,
        /// The radix, as written.
        radix: String,
        /// The digits.
        digits: String,
    },
    /// `radix#digits#` with a radix outside 2 to 16 or digits not of it.
    #[error("{key}: {radix}#{digits}# is not a based integer (radix 2 to 16)")]
    BadBasedInteger {
        /// The key.
        key: String,
        /// The radix, as written.
        radix: String,
        /// The digits.
        digits: String,
    },
    /// A unit `<...` without its closing `>`.
    #[error("{0}: the unit '<...' is never closed by '>'")]
    OpenUnit(String),
}

/// The deepest nesting of blocks and lists accepted: a corrupt label cannot recurse without end.
const MAX_DEPTH: usize = 64;

/// A parsed label and the number of bytes it took, up to and including its `END` line.
#[derive(Clone, Debug, PartialEq)]
pub struct Label {
    /// The statements of the label, as a block without a name.
    pub root: Block,
    /// Bytes from the start of the text to the end of the `END` statement's line.
    pub len: usize,
}

/// Parses a label from the start of `bytes` up to its `END` statement.
///
/// # Errors
/// [`ParseError`] naming the line: a statement that is not `KEY = VALUE`, an unterminated
/// string, comment, list or block, a block closed by the wrong `END_...`, text that is not
/// ASCII or UTF-8, or no `END` statement before the bytes run out.
pub fn parse(bytes: &[u8]) -> Result<Label, ParseError> {
    let mut p = Parser { bytes, pos: 0, line: 1 };
    let mut stack: Vec<Block> = vec![Block::default()];
    loop {
        p.skip_blank()?;
        let line = p.line;
        let Some(word) = p.word() else {
            return Err(match p.peek() {
                None => p.error(Syntax::NoEnd),
                Some(c) => p.error(Syntax::NotAKeyword(char::from(c))),
            });
        };
        let upper = word.to_ascii_uppercase();
        if upper == "END" {
            p.skip_line_spaces();
            if p.peek() != Some(b'=') {
                if stack.len() > 1 {
                    let open = stack.last().map_or(0, |b| b.line);
                    return Err(ParseError { line, syntax: Syntax::EndInBlock { open } });
                }
                p.rest_of_line();
                let root = stack.pop().unwrap_or_default();
                return Ok(Label { root, len: p.pos });
            }
        }
        p.skip_line_spaces();
        if p.peek() != Some(b'=') {
            // END_OBJECT and END_GROUP may stand alone.
            if let Some(kind) = upper.strip_prefix("END_") {
                close(&mut stack, kind, None, line)?;
                continue;
            }
            return Err(p.error(Syntax::NoEquals(word)));
        }
        p.pos += 1;
        p.skip_blank()?;
        match upper.as_str() {
            "OBJECT" | "GROUP" | "BEGIN_OBJECT" | "BEGIN_GROUP" => {
                if stack.len() > MAX_DEPTH {
                    return Err(p.error(Syntax::BlocksTooDeep));
                }
                let name = p.name(&word)?;
                let kind = upper.trim_start_matches("BEGIN_").to_owned();
                stack.push(Block { kind, name, line, items: Vec::new() });
            }
            "END_OBJECT" | "END_GROUP" => {
                let name = p.name(&word)?;
                close(&mut stack, &upper["END_".len()..], Some(&name), line)?;
            }
            _ => {
                let value = p.value(&word, 0)?;
                if let Some(b) = stack.last_mut() {
                    b.items.push(Item::Attribute { key: word, value, line });
                }
            }
        }
    }
}

/// Closes the innermost block with `END_<kind> [= name]`.
fn close(
    stack: &mut Vec<Block>,
    kind: &str,
    name: Option<&str>,
    line: usize,
) -> Result<(), ParseError> {
    let err = |syntax: Syntax| Err(ParseError { line, syntax });
    let nothing_to_close = || Syntax::NothingToClose { kind: kind.to_owned() };
    if stack.len() < 2 {
        return err(nothing_to_close());
    }
    let Some(block) = stack.pop() else { return err(nothing_to_close()) };
    if block.kind != kind {
        return err(Syntax::WrongEnd {
            kind: kind.to_owned(),
            open: block.kind,
            name: block.name,
            line: block.line,
        });
    }
    if let Some(n) = name
        && !n.eq_ignore_ascii_case(&block.name)
    {
        return err(Syntax::WrongName {
            kind: kind.to_owned(),
            closing: n.to_owned(),
            name: block.name,
            line: block.line,
        });
    }
    if let Some(parent) = stack.last_mut() {
        parent.items.push(Item::Block(block));
    }
    Ok(())
}

struct Parser<'a> {
    bytes: &'a [u8],
    pos: usize,
    line: usize,
}

/// Whether `c` may be part of a bare word (a keyword, a name or a symbol value).
fn word_byte(c: u8) -> bool {
    c.is_ascii_alphanumeric() || matches!(c, b'_' | b'^' | b':' | b'.' | b'-' | b'+' | b'/')
}

impl Parser<'_> {
    fn peek(&self) -> Option<u8> {
        self.bytes.get(self.pos).copied()
    }

    fn error(&self, syntax: Syntax) -> ParseError {
        ParseError { line: self.line, syntax }
    }

    fn bump(&mut self) -> Option<u8> {
        let c = self.peek()?;
        self.pos += 1;
        if c == b'\n' {
            self.line += 1;
        }
        Some(c)
    }

    /// Spaces and tabs on this line.
    fn skip_line_spaces(&mut self) {
        while matches!(self.peek(), Some(b' ' | b'\t')) {
            self.pos += 1;
        }
    }

    /// Everything to the end of the line (past its line break).
    fn rest_of_line(&mut self) {
        while let Some(c) = self.bump() {
            if c == b'\n' {
                break;
            }
        }
    }

    /// White space, line breaks and comments.
    fn skip_blank(&mut self) -> Result<(), ParseError> {
        loop {
            match self.peek() {
                Some(b' ' | b'\t' | b'\r' | b'\n' | b'\x0c' | b'\0') => {
                    self.bump();
                }
                Some(b'#') => self.rest_of_line(),
                Some(b'/') if self.bytes.get(self.pos + 1) == Some(&b'*') => {
                    let start = self.line;
                    self.pos += 2;
                    loop {
                        match self.bump() {
                            None => {
                                return Err(ParseError {
                                    line: start,
                                    syntax: Syntax::OpenComment,
                                });
                            }
                            Some(b'*') if self.peek() == Some(b'/') => {
                                self.pos += 1;
                                break;
                            }
                            Some(_) => {}
                        }
                    }
                }
                _ => return Ok(()),
            }
        }
    }

    /// A bare word, `None` when none starts here.
    fn word(&mut self) -> Option<String> {
        let start = self.pos;
        while self.peek().is_some_and(word_byte) {
            self.pos += 1;
        }
        (self.pos > start).then(|| String::from_utf8_lossy(&self.bytes[start..self.pos]).into())
    }

    /// The name of a block: a bare word or a quoted one.
    fn name(&mut self, keyword: &str) -> Result<String, ParseError> {
        match self.peek() {
            Some(b'"' | b'\'') => match self.value(keyword, 0)? {
                Value::Text(s) | Value::Symbol(s) => Ok(s),
                _ => Err(self.error(Syntax::NoName(keyword.to_owned()))),
            },
            _ => {
                self.word().ok_or_else(|| self.error(Syntax::NoNameAfterEquals(keyword.to_owned())))
            }
        }
    }

    /// A value after `key =`.
    fn value(&mut self, key: &str, depth: usize) -> Result<Value, ParseError> {
        if depth > MAX_DEPTH {
            return Err(self.error(Syntax::ListsTooDeep(key.to_owned())));
        }
        match self.peek() {
            None => Err(self.error(Syntax::ValueAtEnd(key.to_owned()))),
            Some(open @ (b'(' | b'{')) => {
                let close = if open == b'(' { b')' } else { b'}' };
                let start = self.line;
                self.pos += 1;
                let mut items = Vec::new();
                loop {
                    self.skip_blank()?;
                    if self.peek() == Some(close) {
                        self.pos += 1;
                        break;
                    }
                    if !items.is_empty() {
                        if self.peek() != Some(b',') {
                            return Err(self.error(Syntax::ListSeparator {
                                key: key.to_owned(),
                                close: char::from(close),
                                open: start,
                            }));
                        }
                        self.pos += 1;
                        self.skip_blank()?;
                    }
                    items.push(self.value(key, depth + 1)?);
                }
                Ok(Value::List(items))
            }
            Some(b'"') => {
                let start = self.line;
                self.pos += 1;
                let mut raw = Vec::new();
                loop {
                    match self.bump() {
                        None => {
                            return Err(ParseError {
                                line: start,
                                syntax: Syntax::OpenText(key.to_owned()),
                            });
                        }
                        Some(b'"') => break,
                        Some(c) => raw.push(c),
                    }
                }
                let text = String::from_utf8_lossy(&raw);
                let joined: Vec<&str> = text.split(['\r', '\n']).map(str::trim).collect();
                let joined = joined.into_iter().filter(|s| !s.is_empty()).collect::<Vec<_>>();
                Ok(Value::Text(joined.join(" ")))
            }
            Some(b'\'') => {
                let Some(s) = self.delimited(b'\'') else {
                    return Err(self.error(Syntax::OpenSymbol(key.to_owned())));
                };
                Ok(Value::Symbol(s))
            }
            Some(_) => {
                let Some(word) = self.word() else {
                    let found = self.peek().map_or('?', char::from);
                    return Err(self.error(Syntax::NoValue { key: key.to_owned(), found }));
                };
                // A based integer: radix # digits #.
                if self.peek() == Some(b'#')
                    && let Ok(radix) = word.trim_start_matches(['+', '-']).parse::<u32>()
                {
                    return self.based(key, &word, radix);
                }
                let number = number(&word);
                let Some((value, integer)) = number else {
                    return Ok(Value::Symbol(word));
                };
                let unit = self.unit(key)?;
                Ok(Value::Number { value, integer, radix: None, unit })
            }
        }
    }

    /// The digits and closing `#` of a based integer after `radix#`.
    fn based(&mut self, key: &str, word: &str, radix: u32) -> Result<Value, ParseError> {
        self.pos += 1;
        let start = self.pos;
        while self.peek().is_some_and(|c| c.is_ascii_alphanumeric()) {
            self.pos += 1;
        }
        let digits = String::from_utf8_lossy(&self.bytes[start..self.pos]).into_owned();
        if self.peek() != Some(b'#') {
            return Err(self.error(Syntax::OpenBasedInteger {
                key: key.to_owned(),
                radix: word.to_owned(),
                digits,
            }));
        }
        self.pos += 1;
        let parsed = if (2..=16).contains(&radix) {
            i128::from_str_radix(&digits, radix).ok().filter(|_| !digits.is_empty())
        } else {
            None
        };
        let Some(mut integer) = parsed else {
            return Err(self.error(Syntax::BadBasedInteger {
                key: key.to_owned(),
                radix: word.to_owned(),
                digits,
            }));
        };
        if word.starts_with('-') {
            integer = -integer;
        }
        let unit = self.unit(key)?;
        Ok(Value::Number {
            value: integer as f64,
            integer: Some(integer),
            radix: Some(radix),
            unit,
        })
    }

    /// An optional unit `<...>` after a number.
    fn unit(&mut self, key: &str) -> Result<Option<String>, ParseError> {
        let save = (self.pos, self.line);
        self.skip_line_spaces();
        if self.peek() != Some(b'<') {
            (self.pos, self.line) = save;
            return Ok(None);
        }
        let Some(unit) = self.delimited(b'>') else {
            return Err(self.error(Syntax::OpenUnit(key.to_owned())));
        };
        Ok(Some(unit.trim().to_owned()))
    }

    /// The text after the opening delimiter at the position up to `close` on the same line,
    /// the position then past `close`; `None`, the position at the line's end, when the line
    /// ends first.
    fn delimited(&mut self, close: u8) -> Option<String> {
        self.pos += 1;
        let start = self.pos;
        while self.peek().is_some_and(|c| c != close && c != b'\n') {
            self.pos += 1;
        }
        if self.peek() != Some(close) {
            return None;
        }
        let text = String::from_utf8_lossy(&self.bytes[start..self.pos]).into_owned();
        self.pos += 1;
        Some(text)
    }
}

/// A decimal number: its value, and its exact value when it is an integer.
fn number(word: &str) -> Option<(f64, Option<i128>)> {
    let digits = word.trim_start_matches(['+', '-']);
    let first = digits.bytes().next()?;
    if !(first.is_ascii_digit() || first == b'.') {
        return None;
    }
    if let Ok(i) = word.parse::<i128>() {
        return Some((i as f64, Some(i)));
    }
    // Reals: digits, an optional point, an optional exponent; nothing else (not dates).
    let ok =
        digits.bytes().all(|c| c.is_ascii_digit() || matches!(c, b'.' | b'e' | b'E' | b'+' | b'-'));
    if !ok {
        return None;
    }
    word.parse::<f64>().ok().filter(|v| v.is_finite()).map(|v| (v, None))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, reason = "a failing test should stop loudly")]
    #![allow(clippy::float_cmp, reason = "parsed numbers are exact")]

    use super::*;

    #[test]
    fn a_hirise_style_label_parses_into_its_tree() {
        let text = "PDS_VERSION_ID = PDS3\r\n\
            /* a comment\r\n over two lines */\r\n\
            RECORD_BYTES = 16\r\n\
            ^IMAGE = 3\r\n\
            ^OTHER = (\"X.IMG\", 5 <BYTES>)\r\n\
            NOTE = \"two\r\n    lines\"\r\n\
            OBJECT = IMAGE\r\n\
              LINES = 2\r\n\
              SAMPLE_TYPE = PC_REAL\r\n\
              MISSING_CONSTANT = 16#FF7FFFFB#\r\n\
              MASK = 2#1011#\r\n\
              SCALING_FACTOR = 1.5E-1\r\n\
              OFFSET = -3.0\r\n\
              WHEN = 2007-01-01T00:00:00.000Z\r\n\
              NAME = 'sym bol'\r\n\
              NESTED = ((1, 2), {a, b})\r\n\
            END_OBJECT = IMAGE\r\n\
            GROUP = G\r\n\
              SCALE = 1.0 <METERS/PIXEL>\r\n\
            END_GROUP\r\n\
            END\r\n\0\0binary after END: ( \" unclosed";
        let label = parse(text.as_bytes()).unwrap();
        assert_eq!(&text.as_bytes()[label.len..], b"\0\0binary after END: ( \" unclosed");
        let r = &label.root;
        assert_eq!(r.get("record_bytes").unwrap().0.as_number(), Some((16.0, None)));
        assert_eq!(r.get("^IMAGE").unwrap().1, 5);
        let other = r.get("^OTHER").unwrap().0;
        let Value::List(items) = other else { panic!("{other:?}") };
        assert_eq!(items[0], Value::Text("X.IMG".into()));
        assert_eq!(items[1].as_number(), Some((5.0, Some("BYTES"))));
        assert_eq!(r.get("NOTE").unwrap().0, &Value::Text("two lines".into()));
        let image = r.block("image").unwrap();
        assert_eq!((image.kind.as_str(), image.line), ("OBJECT", 9));
        assert_eq!(image.get("SAMPLE_TYPE").unwrap().0.as_str(), Some("PC_REAL"));
        let missing = image.get("MISSING_CONSTANT").unwrap().0;
        assert_eq!(
            missing,
            &Value::Number {
                value: f64::from(0xFF7F_FFFB_u32),
                integer: Some(0xFF7F_FFFB),
                radix: Some(16),
                unit: None
            }
        );
        assert_eq!(missing.to_string(), "16#FF7FFFFB#");
        assert_eq!(image.get("MASK").unwrap().0.as_number(), Some((11.0, None)));
        assert_eq!(image.get("SCALING_FACTOR").unwrap().0.as_number(), Some((0.15, None)));
        assert_eq!(image.get("OFFSET").unwrap().0.as_number(), Some((-3.0, None)));
        assert_eq!(image.get("WHEN").unwrap().0.as_str(), Some("2007-01-01T00:00:00.000Z"));
        assert_eq!(image.get("NAME").unwrap().0.as_str(), Some("sym bol"));
        assert_eq!(image.get("NESTED").unwrap().0.to_string(), "((1, 2), (a, b))");
        let g = r.block("G").unwrap();
        assert_eq!(g.kind, "GROUP");
        assert_eq!(g.get("SCALE").unwrap().0.as_number(), Some((1.0, Some("METERS/PIXEL"))));
    }

    #[test]
    fn pvl_comments_and_mixed_case_parse() {
        let text = "Object = IsisCube\n  # a comment\n  Group = Core\n    StartByte = 65537\n  \
                    End_Group\nEnd_Object\nEnd\n";
        let label = parse(text.as_bytes()).unwrap();
        let core = label.root.block("ISISCUBE").unwrap().block("core").unwrap();
        assert_eq!(core.get("startbyte").unwrap().0.as_number(), Some((65537.0, None)));
        assert_eq!(label.len, text.len());
    }

    #[test]
    fn errors_name_the_line() {
        let cases: &[(&str, usize, &str)] = &[
            ("A = 1\nB 2\nEND\n", 2, "expected '=' after 'B'"),
            ("A = 1\n", 2, "without an END"),
            ("A = \"open\nEND\n", 1, "never closed"),
            ("/* open\nEND\n", 1, "never closed"),
            ("OBJECT = X\nEND_GROUP\nEND\n", 2, "expected END_OBJECT"),
            ("OBJECT = X\nEND_OBJECT = Y\nEND\n", 2, "closes the OBJECT X"),
            ("OBJECT = X\nEND\n", 2, "before the block opened on line 1"),
            ("END_OBJECT\nEND\n", 1, "without an open"),
            ("A = (1, 2\nEND\n", 2, "expected ','"),
            ("A = 16#FG#\nEND\n", 1, "not a based integer"),
            ("A = 1 <KM\nEND\n", 1, "never closed by '>'"),
            ("A = \nEND = 1", 2, "expected a keyword, found '='"),
            ("A = )\nEND\n", 1, "has no value"),
            ("= 1\nEND\n", 1, "expected a keyword"),
        ];
        for (text, line, needle) in cases {
            let e = parse(text.as_bytes()).unwrap_err();
            assert_eq!(e.line, *line, "{text:?}: {e}");
            assert!(e.to_string().contains(needle), "{text:?}: {e}");
        }
    }

    #[test]
    fn deep_nesting_and_garbage_fail_without_panicking() {
        let deep = format!("A = {}1{}\nEND\n", "(".repeat(1000), ")".repeat(1000));
        assert!(matches!(parse(deep.as_bytes()).unwrap_err().syntax, Syntax::ListsTooDeep(_)));
        let blocks = "OBJECT = X\n".repeat(1000);
        assert_eq!(parse(blocks.as_bytes()).unwrap_err().syntax, Syntax::BlocksTooDeep);
        let text = b"PDS_VERSION_ID = PDS3\nOBJECT = IMAGE\n LINES = (1, \"a\", 16#F#, 'x') <M>\nEND_OBJECT\nEND\n";
        for len in 0..text.len() {
            let _ = parse(&text[..len]);
        }
        let mut bytes = text.to_vec();
        for i in 0..bytes.len() {
            for flip in [0xff, 0x80, 0x20, 0x01] {
                bytes[i] ^= flip;
                let _ = parse(&bytes);
                bytes[i] ^= flip;
            }
        }
    }
}
