//! A minimal ISO 10303-21 (STEP Part 21) parser: enough to re-read what we write and the
//! usual files of other writers. Entity instances `#n=NAME(args);` and complex instances
//! `#n=(A(..)B(..));`; values are strings, integers, reals (which must contain a `.`, as the
//! standard requires), enumerations `.X.`, lists, references `#n`, typed values
//! `NAME(value)`, `$` and `*`, and binaries `"..."`. Comments `/* */` are skipped.
//!
//! It works on bytes and never panics: malformed input is a [`ParseError`] with its line.

/// A parameter value.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// `#n`.
    Ref(usize),
    /// `'...'` with `''` undoubled (other escapes kept as written).
    Str(String),
    /// An integer (no `.`).
    Int(i64),
    /// A real (with `.`).
    Real(f64),
    /// `.NAME.`.
    Enum(String),
    /// `( ... )`.
    List(Vec<Value>),
    /// `NAME(value, ...)` inside a parameter list.
    Typed(String, Vec<Value>),
    /// `$`.
    Unset,
    /// `*`.
    Derived,
    /// `"..."`.
    Binary(String),
}

/// `NAME(args)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// Upper-case entity name.
    pub name: String,
    /// Parameters.
    pub args: Vec<Value>,
}

/// A parsed file.
#[derive(Debug, Clone, Default)]
pub struct P21 {
    /// HEADER records.
    pub header: Vec<Record>,
    /// Entity instances indexed by id: one record (simple) or several (complex); `None` for
    /// ids not defined. (A dense vector: ids are small and mostly contiguous, and this is
    /// several times faster than a map on 10⁶ instances.)
    pub entities: Vec<Option<Vec<Record>>>,
    /// Ids in file order.
    pub order: Vec<usize>,
}

/// A syntax error.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("line {line}: {message}")]
pub struct ParseError {
    /// 1-based line.
    pub line: usize,
    /// What was expected.
    pub message: String,
}

struct Lexer<'a> {
    s: &'a [u8],
    i: usize,
    line: usize,
}

impl<'a> Lexer<'a> {
    fn err<T>(&self, m: impl Into<String>) -> Result<T, ParseError> {
        Err(ParseError {
            line: self.line,
            message: m.into(),
        })
    }

    fn skip(&mut self) -> Result<(), ParseError> {
        loop {
            match self.s.get(self.i) {
                Some(b'\n') => {
                    self.line += 1;
                    self.i += 1;
                }
                Some(c) if c.is_ascii_whitespace() => self.i += 1,
                Some(b'/') if self.s.get(self.i + 1) == Some(&b'*') => {
                    self.i += 2;
                    loop {
                        match self.s.get(self.i) {
                            None => return self.err("unterminated comment"),
                            Some(b'*') if self.s.get(self.i + 1) == Some(&b'/') => {
                                self.i += 2;
                                break;
                            }
                            Some(b'\n') => {
                                self.line += 1;
                                self.i += 1;
                            }
                            _ => self.i += 1,
                        }
                    }
                }
                _ => return Ok(()),
            }
        }
    }

    fn peek(&mut self) -> Result<Option<u8>, ParseError> {
        self.skip()?;
        Ok(self.s.get(self.i).copied())
    }

    fn expect(&mut self, c: u8) -> Result<(), ParseError> {
        if self.peek()? == Some(c) {
            self.i += 1;
            Ok(())
        } else {
            self.err(format!("expected '{}'", c as char))
        }
    }

    fn keyword(&mut self) -> Result<String, ParseError> {
        self.skip()?;
        let st = self.i;
        while let Some(&c) = self.s.get(self.i) {
            if c.is_ascii_alphanumeric() || c == b'_' || c == b'-' {
                self.i += 1;
            } else {
                break;
            }
        }
        if st == self.i {
            return self.err("expected a keyword");
        }
        // Only ASCII bytes were accepted above.
        Ok(std::str::from_utf8(&self.s[st..self.i])
            .unwrap_or("")
            .to_ascii_uppercase())
    }

    fn uint(&mut self) -> Result<usize, ParseError> {
        let st = self.i;
        while self.s.get(self.i).is_some_and(u8::is_ascii_digit) {
            self.i += 1;
        }
        std::str::from_utf8(&self.s[st..self.i])
            .ok()
            .and_then(|t| t.parse().ok())
            .map_or_else(|| self.err("expected an instance number"), Ok)
    }

    fn string(&mut self) -> Result<String, ParseError> {
        self.i += 1;
        let mut out = Vec::new();
        loop {
            match self.s.get(self.i) {
                None => return self.err("unterminated string"),
                Some(b'\'') if self.s.get(self.i + 1) == Some(&b'\'') => {
                    out.push(b'\'');
                    self.i += 2;
                }
                Some(b'\'') => {
                    self.i += 1;
                    break;
                }
                Some(&c) => {
                    if c == b'\n' {
                        self.line += 1;
                    }
                    out.push(c);
                    self.i += 1;
                }
            }
        }
        Ok(String::from_utf8_lossy(&out).into_owned())
    }

    fn number(&mut self) -> Result<Value, ParseError> {
        let st = self.i;
        while let Some(&c) = self.s.get(self.i) {
            if c.is_ascii_digit() || matches!(c, b'+' | b'-' | b'.' | b'E' | b'e') {
                self.i += 1;
            } else {
                break;
            }
        }
        let t = std::str::from_utf8(&self.s[st..self.i]).unwrap_or("");
        if t.contains('.') {
            // Rust does not take "1.E-3": insert the optional fraction digit.
            let parsed = match t.find([b'E', b'e'].map(char::from)) {
                Some(k) if k > 0 && t.as_bytes()[k - 1] == b'.' => {
                    format!("{}0{}", &t[..k], &t[k..]).parse::<f64>()
                }
                _ => t.parse::<f64>(),
            };
            match parsed {
                Ok(x) if x.is_finite() => Ok(Value::Real(x)),
                _ => self.err(format!("bad real '{t}'")),
            }
        } else if t.contains(['E', 'e']) {
            self.err(format!(
                "real without a decimal point '{t}' (ISO 10303-21 requires one)"
            ))
        } else {
            match t.parse::<i64>() {
                Ok(x) => Ok(Value::Int(x)),
                Err(_) => self.err(format!("bad integer '{t}'")),
            }
        }
    }

    fn value(&mut self) -> Result<Value, ParseError> {
        match self.peek()? {
            Some(b'#') => {
                self.i += 1;
                Ok(Value::Ref(self.uint()?))
            }
            Some(b'\'') => Ok(Value::Str(self.string()?)),
            Some(b'"') => {
                self.i += 1;
                let st = self.i;
                while self.s.get(self.i).is_some_and(|&c| c != b'"') {
                    self.i += 1;
                }
                if self.i >= self.s.len() {
                    return self.err("unterminated binary");
                }
                let t = String::from_utf8_lossy(&self.s[st..self.i]).into_owned();
                self.i += 1;
                Ok(Value::Binary(t))
            }
            Some(b'$') => {
                self.i += 1;
                Ok(Value::Unset)
            }
            Some(b'*') => {
                self.i += 1;
                Ok(Value::Derived)
            }
            Some(b'.') => {
                self.i += 1;
                let st = self.i;
                while self
                    .s
                    .get(self.i)
                    .is_some_and(|&c| c.is_ascii_alphanumeric() || c == b'_')
                {
                    self.i += 1;
                }
                let t = String::from_utf8_lossy(&self.s[st..self.i]).to_ascii_uppercase();
                self.expect(b'.')?;
                Ok(Value::Enum(t))
            }
            Some(b'(') => Ok(Value::List(self.list()?)),
            Some(c) if c.is_ascii_digit() || c == b'-' || c == b'+' => self.number(),
            Some(c) if c.is_ascii_alphabetic() || c == b'_' => {
                let name = self.keyword()?;
                let args = self.list()?;
                Ok(Value::Typed(name, args))
            }
            Some(c) => self.err(format!("unexpected '{}'", c as char)),
            None => self.err("unexpected end of file"),
        }
    }

    fn list(&mut self) -> Result<Vec<Value>, ParseError> {
        self.expect(b'(')?;
        let mut out = Vec::new();
        if self.peek()? == Some(b')') {
            self.i += 1;
            return Ok(out);
        }
        loop {
            out.push(self.value()?);
            match self.peek()? {
                Some(b',') => self.i += 1,
                Some(b')') => {
                    self.i += 1;
                    return Ok(out);
                }
                _ => return self.err("expected ',' or ')'"),
            }
        }
    }

    fn record(&mut self) -> Result<Record, ParseError> {
        let name = self.keyword()?;
        let args = self.list()?;
        Ok(Record { name, args })
    }
}

/// Parse a whole Part 21 file.
pub fn parse(bytes: &[u8]) -> Result<P21, ParseError> {
    let mut lx = Lexer {
        s: bytes,
        i: 0,
        line: 1,
    };
    if lx.keyword()? != "ISO-10303-21" {
        return lx.err("missing 'ISO-10303-21;'");
    }
    lx.expect(b';')?;
    if lx.keyword()? != "HEADER" {
        return lx.err("missing 'HEADER;'");
    }
    lx.expect(b';')?;
    let mut out = P21::default();
    loop {
        let k = lx.keyword()?;
        if k == "ENDSEC" {
            lx.expect(b';')?;
            break;
        }
        let args = lx.list()?;
        lx.expect(b';')?;
        out.header.push(Record { name: k, args });
    }
    if lx.keyword()? != "DATA" {
        return lx.err("missing 'DATA;'");
    }
    // Optional section parameters: DATA('name', (schemas));
    if lx.peek()? == Some(b'(') {
        lx.list()?;
    }
    lx.expect(b';')?;
    loop {
        match lx.peek()? {
            Some(b'#') => {
                lx.i += 1;
                let id = lx.uint()?;
                lx.expect(b'=')?;
                let recs = if lx.peek()? == Some(b'(') {
                    lx.i += 1;
                    let mut v = Vec::new();
                    while lx.peek()? != Some(b')') {
                        v.push(lx.record()?);
                    }
                    lx.i += 1;
                    v
                } else {
                    vec![lx.record()?]
                };
                lx.expect(b';')?;
                if id > 100_000_000 {
                    return lx.err(format!("instance number #{id} too large"));
                }
                if out.entities.len() <= id {
                    out.entities.resize(id + 1, None);
                }
                if out.entities[id].is_some() {
                    return lx.err(format!("instance #{id} defined twice"));
                }
                out.entities[id] = Some(recs);
                out.order.push(id);
            }
            _ => {
                if lx.keyword()? != "ENDSEC" {
                    return lx.err("expected an instance or ENDSEC");
                }
                lx.expect(b';')?;
                break;
            }
        }
    }
    if lx.keyword()? != "END-ISO-10303-21" {
        return lx.err("missing 'END-ISO-10303-21;'");
    }
    lx.expect(b';')?;
    Ok(out)
}

impl P21 {
    /// The records of instance `id`, if defined.
    pub fn get(&self, id: usize) -> Option<&[Record]> {
        self.entities.get(id).and_then(|e| e.as_deref())
    }

    /// Every reference `#n` that names no instance, as (referring id, missing id).
    pub fn unresolved(&self) -> Vec<(usize, usize)> {
        fn walk(v: &Value, from: usize, p: &P21, out: &mut Vec<(usize, usize)>) {
            match v {
                Value::Ref(r) if p.get(*r).is_none() => out.push((from, *r)),
                Value::List(l) | Value::Typed(_, l) => l.iter().for_each(|x| walk(x, from, p, out)),
                _ => {}
            }
        }
        let mut out = Vec::new();
        for &id in &self.order {
            for r in self.get(id).unwrap_or(&[]) {
                for a in &r.args {
                    walk(a, id, self, &mut out);
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_simple_and_complex_instances() {
        let t = b"ISO-10303-21;\nHEADER;\nFILE_NAME('a''b',('x'));\nENDSEC;\nDATA;\n\
            /* c */ #1=CARTESIAN_POINT('',(1.,-2.5E-3,0.E0));\n\
            #2=(LENGTH_UNIT()NAMED_UNIT(*)SI_UNIT(.MILLI.,.METRE.));\n\
            #3=UNCERTAINTY_MEASURE_WITH_UNIT(LENGTH_MEASURE(1.E-7),#2,'a',$);\n\
            ENDSEC;\nEND-ISO-10303-21;\n";
        let p = parse(t).unwrap();
        assert_eq!(p.header[0].args[0], Value::Str("a'b".into()));
        assert_eq!(
            p.get(1).unwrap()[0].args[1],
            Value::List(vec![Value::Real(1.0), Value::Real(-2.5e-3), Value::Real(0.0)])
        );
        assert_eq!(p.get(2).unwrap().len(), 3);
        assert_eq!(p.get(2).unwrap()[2].args[0], Value::Enum("MILLI".into()));
        assert!(p.unresolved().is_empty());
    }

    #[test]
    fn rejects_reals_without_point_and_reports_lines() {
        let t = b"ISO-10303-21;\nHEADER;\nENDSEC;\nDATA;\n#1=A((1E-3));\nENDSEC;\nEND-ISO-10303-21;\n";
        let e = parse(t).unwrap_err();
        assert_eq!(e.line, 5, "{e}");
        assert!(parse(b"ISO-10303-21;\nHEADER;\nENDSEC;\nDATA;\n#1=A(#2);\n").is_err());
        let t = b"ISO-10303-21;\nHEADER;\nENDSEC;\nDATA;\n#1=A(#2);\nENDSEC;\nEND-ISO-10303-21;\n";
        assert_eq!(parse(t).unwrap().unresolved(), vec![(1, 2)]);
    }
}
