//! A structural check of an ISO 10303-21 (STEP) exchange file, the
//! container every IFC file is written in (ISO 10303-21:2016, §5–§12), that
//! tells a broken file from a file with broken records.
//!
//! The IFC mesher is tolerant by design: it skips what it cannot scan, and
//! says nothing. A service must instead say *where* a file is broken, and
//! must not refuse a whole export for one record nothing depends on. So this
//! pass runs first, in one pass and linear time, and sorts faults in two:
//!
//! - the **file** is refused ([`StepError`], naming the line): it is not
//!   STEP, its HEADER or DATA section is missing, or it is truncated. What a
//!   truncated file lost cannot be named, so nothing of it is trusted.
//! - a **record** is broken ([`BrokenRecord`], naming its line and entity):
//!   bad syntax inside it (the scan picks up again at the next record), an
//!   instance number defined twice, a reference to an entity the file does
//!   not define, or a reference cycle (the standard's instance model is a
//!   DAG; a cycle would loop a naive reader). [`Checked::fault_under`] tells
//!   whether a record depends on a broken one, and [`Checked::sanitized`]
//!   blanks out the records the mesher must not read (bad syntax, cycles);
//!   a dangling reference it reads as a reference to nothing.
//!
//! It checks structure only, not the IFC schema.

use std::borrow::Cow;
use std::collections::HashMap;

use thiserror::Error;

/// Where and why a STEP file as a whole is malformed.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("line {line}{}: {message}", entity.map(|e| format!(", entity #{e}")).unwrap_or_default())]
pub struct StepError {
    /// 1-based line of the fault.
    pub line: usize,
    /// The entity instance the fault is in, if any.
    pub entity: Option<u32>,
    /// What is wrong.
    pub message: String,
}

/// A record of the file that cannot be read, in a file that can.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("line {line}, {}{}: {reason}",
    entity.map_or("a record".to_string(), |e| format!("entity #{e}")),
    if class.is_empty() { String::new() } else { format!(" ({class})") })]
pub struct BrokenRecord {
    /// 1-based line it starts on.
    pub line: usize,
    /// Its instance number, if it could be read.
    pub entity: Option<u32>,
    /// Its class as the file spells it (`IFCWINDOWSTYLE`), if it could be read.
    pub class: String,
    /// What is wrong with it.
    pub reason: String,
}

/// What a well-formed file holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Summary {
    /// Entity instances in its DATA sections.
    pub entities: usize,
    /// References between them.
    pub references: usize,
}

/// A file that reads as STEP: what it holds, its broken records, and which
/// records depend on them.
#[derive(Debug, Clone)]
pub struct Checked {
    /// Counts of the file.
    pub summary: Summary,
    /// Its broken records, in file order.
    pub broken: Vec<BrokenRecord>,
    /// Instance number → index of its first definition.
    index: HashMap<u32, usize>,
    /// Per record: the index into `broken` of a broken record it depends on
    /// (itself included), if any.
    cause: Vec<Option<usize>>,
    lines: Vec<usize>,
    /// Byte ranges of the records to blank out.
    spans: Vec<(usize, usize)>,
}

impl Checked {
    /// The broken record that record `id` is or depends on through its
    /// references, if any (an id the file does not define is its own fault,
    /// reported where it is referred to).
    pub fn fault_under(&self, id: u32) -> Option<&BrokenRecord> {
        let k = *self.index.get(&id)?;
        self.cause[k].map(|b| &self.broken[b])
    }

    /// The line record `id` starts on.
    pub fn line_of(&self, id: u32) -> Option<usize> {
        self.index.get(&id).map(|&k| self.lines[k])
    }

    /// `text` with the records that do not parse, and those on a cycle,
    /// blanked out (line breaks kept, so lines and offsets stay the same):
    /// references to them no longer resolve. `text` itself when there are
    /// none.
    pub fn sanitized<'a>(&self, text: &'a str) -> Cow<'a, str> {
        if self.spans.is_empty() {
            return Cow::Borrowed(text);
        }
        let mut bytes = text.as_bytes().to_vec();
        for &(from, to) in &self.spans {
            for b in &mut bytes[from..to] {
                if *b != b'\n' {
                    *b = b' ';
                }
            }
        }
        // Only ASCII bytes became spaces, and only whole records (which
        // start and end on ASCII), so the text stays UTF-8.
        Cow::Owned(String::from_utf8(bytes).unwrap_or_else(|_| text.to_string()))
    }
}

/// Checks that `text` is a complete STEP file, and finds its broken records
/// and what depends on them.
pub fn check(text: &str) -> Result<Checked, StepError> {
    let mut scan = Scanner::new(text.as_bytes());
    let mut graph = scan.file()?;
    Ok(graph.resolve(text.as_bytes()))
}

/// The instance graph: entity `k` refers to `targets[start[k]..start[k+1]]`.
#[derive(Default)]
struct Graph {
    ids: Vec<u32>,
    lines: Vec<usize>,
    /// Byte offset each record starts at.
    offsets: Vec<usize>,
    start: Vec<usize>,
    /// Referenced ids.
    targets: Vec<u32>,
    /// Line of each reference, for the message.
    target_lines: Vec<usize>,
    /// Records that do not parse.
    faults: Vec<Fault>,
}

/// A record that does not parse.
struct Fault {
    /// Its node; none when its instance number cannot be read.
    node: Option<usize>,
    class: String,
    reason: String,
    /// Its bytes, to blank out.
    span: (usize, usize),
    line: usize,
}

impl Graph {
    /// Resolves references, marks duplicates, dangling references and
    /// cycles as broken, and spreads each fault to the records that depend
    /// on it.
    fn resolve(&mut self, bytes: &[u8]) -> Checked {
        let n = self.ids.len();
        let mut reason: Vec<Option<String>> = vec![None; n];
        let mut class: Vec<String> = vec![String::new(); n];
        let mut spans = Vec::new();
        let mut orphans = Vec::new();
        for f in std::mem::take(&mut self.faults) {
            spans.push(f.span);
            match f.node {
                Some(k) => {
                    reason[k] = Some(f.reason);
                    class[k] = f.class;
                }
                None => orphans.push(BrokenRecord {
                    line: f.line,
                    entity: None,
                    class: f.class,
                    reason: f.reason,
                }),
            }
        }
        let mut index = HashMap::with_capacity(n);
        for (k, &id) in self.ids.iter().enumerate() {
            if let Some(first) = index.insert(id, k) {
                index.insert(id, first);
                let why = format!("is defined twice; first on line {}", self.lines[first]);
                reason[first].get_or_insert_with(|| {
                    format!("is defined twice; again on line {}", self.lines[k])
                });
                reason[k].get_or_insert(why);
            }
        }
        let mut edges = Vec::with_capacity(self.targets.len());
        for (k, why) in reason.iter_mut().enumerate() {
            let refs = self.start[k]..self.start[k + 1];
            let lines = &self.target_lines[refs.clone()];
            for (target, line) in self.targets[refs].iter().zip(lines) {
                let to = index.get(target).copied();
                edges.push(to.unwrap_or(usize::MAX));
                if to.is_none() {
                    why.get_or_insert_with(|| {
                        format!("refers to #{target} (line {line}), which the file does not define")
                    });
                }
            }
        }
        let cyclic = self.mark_cycles(&edges, &mut reason);
        let mut broken = orphans;
        let mut cause = vec![None; n];
        for k in 0..n {
            if let Some(why) = reason[k].take() {
                let from = self.offsets[k];
                let to = next_record(bytes, from + 1).unwrap_or(bytes.len());
                if class[k].is_empty() {
                    class[k] = class_of(&bytes[from..to]);
                }
                if cyclic[k] {
                    spans.push((from, to));
                }
                cause[k] = Some(broken.len());
                broken.push(BrokenRecord {
                    line: self.lines[k],
                    entity: Some(self.ids[k]),
                    class: std::mem::take(&mut class[k]),
                    reason: why,
                });
            }
        }
        broken.sort_by_key(|b| b.line);
        for (i, b) in broken.iter().enumerate() {
            if let Some(&k) = b.entity.and_then(|e| index.get(&e)) {
                cause[k] = Some(i);
            }
        }
        if !broken.is_empty() {
            self.spread(&edges, &mut cause);
        }
        Checked {
            summary: Summary {
                entities: n,
                references: self.targets.len(),
            },
            broken,
            index,
            cause,
            lines: std::mem::take(&mut self.lines),
            spans,
        }
    }

    /// Marks every record that refers, directly or not, to a broken one with
    /// that record's cause: a breadth-first walk of the reversed edges.
    fn spread(&self, edges: &[usize], cause: &mut [Option<usize>]) {
        let n = self.ids.len();
        let mut referrers: Vec<Vec<usize>> = vec![Vec::new(); n];
        for k in 0..n {
            for &to in &edges[self.start[k]..self.start[k + 1]] {
                if to != usize::MAX {
                    referrers[to].push(k);
                }
            }
        }
        let mut queue: std::collections::VecDeque<usize> =
            (0..n).filter(|&k| cause[k].is_some()).collect();
        while let Some(k) = queue.pop_front() {
            for &from in &referrers[k] {
                if cause[from].is_none() {
                    cause[from] = cause[k];
                    queue.push_back(from);
                }
            }
        }
    }

    /// Iterative depth-first search with three colours: a grey target is a
    /// back edge, so a cycle, whose members are the grey stack above it;
    /// each is marked broken and the search goes on. Returns which records
    /// are on a cycle.
    fn mark_cycles(&self, edges: &[usize], reason: &mut [Option<String>]) -> Vec<bool> {
        let mut cyclic = vec![false; self.ids.len()];
        const WHITE: u8 = 0;
        const GREY: u8 = 1;
        const BLACK: u8 = 2;
        let mut colour = vec![WHITE; self.ids.len()];
        let mut stack: Vec<(usize, usize)> = Vec::new();
        for root in 0..self.ids.len() {
            if colour[root] != WHITE {
                continue;
            }
            colour[root] = GREY;
            stack.push((root, self.start[root]));
            while let Some(&mut (node, ref mut next)) = stack.last_mut() {
                if *next == self.start[node + 1] {
                    colour[node] = BLACK;
                    stack.pop();
                    continue;
                }
                let to = edges[*next];
                *next += 1;
                if to == usize::MAX {
                    continue;
                }
                match colour[to] {
                    WHITE => {
                        colour[to] = GREY;
                        stack.push((to, self.start[to]));
                    }
                    GREY => {
                        let why = self.cycle(&stack, to);
                        let from = stack.iter().position(|&(n, _)| n == to).unwrap_or(0);
                        for &(member, _) in &stack[from..] {
                            reason[member].get_or_insert_with(|| why.clone());
                            cyclic[member] = true;
                        }
                    }
                    _ => {}
                }
            }
        }
        cyclic
    }

    fn cycle(&self, stack: &[(usize, usize)], back_to: usize) -> String {
        let from = stack.iter().position(|&(n, _)| n == back_to).unwrap_or(0);
        let path: Vec<String> = stack[from..]
            .iter()
            .map(|&(n, _)| format!("#{}", self.ids[n]))
            .chain(std::iter::once(format!("#{}", self.ids[back_to])))
            .collect();
        let shown = if path.len() > 8 {
            format!(
                "{} … {}",
                path[..4].join(" → "),
                path[path.len() - 2..].join(" → ")
            )
        } else {
            path.join(" → ")
        };
        format!("refers to itself through a cycle: {shown}")
    }
}

struct Scanner<'a> {
    bytes: &'a [u8],
    at: usize,
    line: usize,
    entity: Option<u32>,
}

impl<'a> Scanner<'a> {
    fn new(bytes: &'a [u8]) -> Self {
        Scanner {
            bytes,
            at: 0,
            line: 1,
            entity: None,
        }
    }

    fn fail<T>(&self, message: impl Into<String>) -> Result<T, StepError> {
        Err(StepError {
            line: self.line,
            entity: self.entity,
            message: message.into(),
        })
    }

    fn peek(&self) -> Option<u8> {
        self.bytes.get(self.at).copied()
    }

    fn bump(&mut self) -> Option<u8> {
        let b = self.peek()?;
        self.at += 1;
        if b == b'\n' {
            self.line += 1;
        }
        Some(b)
    }

    /// Skips white space and `/* */` comments.
    fn blank(&mut self) -> Result<(), StepError> {
        loop {
            match self.peek() {
                Some(b) if b.is_ascii_whitespace() => {
                    self.bump();
                }
                Some(b'/') if self.bytes.get(self.at + 1) == Some(&b'*') => {
                    let line = self.line;
                    self.at += 2;
                    loop {
                        match self.bump() {
                            Some(b'*') if self.peek() == Some(b'/') => {
                                self.at += 1;
                                break;
                            }
                            Some(_) => {}
                            None => {
                                return Err(StepError {
                                    line,
                                    entity: self.entity,
                                    message: "a comment is never closed: the file is truncated"
                                        .into(),
                                });
                            }
                        }
                    }
                }
                _ => return Ok(()),
            }
        }
    }

    fn expect(&mut self, byte: u8, what: &str) -> Result<(), StepError> {
        self.blank()?;
        match self.peek() {
            Some(b) if b == byte => {
                self.bump();
                Ok(())
            }
            Some(b) => self.fail(format!("expected {what}, found {}", shown(b))),
            None => self.fail(format!("expected {what}: the file is truncated")),
        }
    }

    /// A keyword: `[A-Za-z_][A-Za-z0-9_-]*`, or `!` and that (user-defined).
    fn keyword(&mut self) -> Result<&'a str, StepError> {
        self.blank()?;
        let from = self.at;
        if self.peek() == Some(b'!') {
            self.at += 1;
        }
        match self.peek() {
            Some(b) if b.is_ascii_alphabetic() || b == b'_' => {}
            Some(b) => return self.fail(format!("expected a keyword, found {}", shown(b))),
            None => return self.fail("expected a keyword: the file is truncated"),
        }
        while matches!(self.peek(), Some(b) if b.is_ascii_alphanumeric() || b == b'_' || b == b'-')
        {
            self.at += 1;
        }
        // Keywords are ASCII, so the slice is on character boundaries.
        let word = std::str::from_utf8(&self.bytes[from..self.at]).unwrap_or("");
        if self.at == self.bytes.len() {
            return self.fail(format!("the file ends inside '{word}': it is truncated"));
        }
        Ok(word)
    }

    fn file(&mut self) -> Result<Graph, StepError> {
        if !matches!(self.keyword(), Ok("ISO-10303-21")) {
            self.line = 1;
            return self.fail("not a STEP file: it does not start with ISO-10303-21;");
        }
        self.expect(b';', "';'")?;
        if self.keyword()? != "HEADER" {
            return self.fail("expected the HEADER section");
        }
        self.expect(b';', "';'")?;
        self.section(None)?;
        let mut graph = Graph::default();
        let mut data = 0;
        loop {
            match self.keyword()? {
                "DATA" => {
                    self.blank()?;
                    if self.peek() == Some(b'(') {
                        self.list(None)?;
                    }
                    self.expect(b';', "';'")?;
                    self.section(Some(&mut graph))?;
                    data += 1;
                }
                "ANCHOR" | "REFERENCE" | "SIGNATURE" => {
                    self.expect(b';', "';'")?;
                    self.section(None)?;
                }
                "END-ISO-10303-21" => {
                    self.expect(b';', "';'")?;
                    break;
                }
                other => return self.fail(format!("unexpected section {other}")),
            }
        }
        if data == 0 {
            return self.fail("the file has no DATA section");
        }
        graph.start.push(graph.targets.len());
        Ok(graph)
    }

    /// Records up to `ENDSEC;`: header records (`NAME(...);`) when `graph` is
    /// `None`, else entity instances (`#id = ...;`).
    fn section(&mut self, mut graph: Option<&mut Graph>) -> Result<(), StepError> {
        loop {
            self.blank()?;
            match (self.peek(), graph.as_deref_mut()) {
                (None, _) => {
                    return self.fail("a section is never closed by ENDSEC: the file is truncated");
                }
                (Some(b'#'), Some(g)) => {
                    let mark = Mark::of(self, g);
                    if let Err(e) = self.instance(g) {
                        self.recover(g, mark, e)?;
                    }
                }
                _ => {
                    let line = self.line;
                    let from = self.at;
                    let name = self.keyword()?;
                    if name == "ENDSEC" {
                        return self.expect(b';', "';'");
                    }
                    if let Some(g) = graph.as_deref_mut() {
                        let e = StepError {
                            line,
                            entity: None,
                            message: format!(
                                "expected an entity instance '#id = ...', found {name}"
                            ),
                        };
                        let mark = Mark {
                            from,
                            line,
                            nodes: g.ids.len(),
                            refs: g.targets.len(),
                        };
                        self.recover(g, mark, e)?;
                        continue;
                    }
                    self.list(None)?;
                    self.expect(b';', "';' after a header record")?;
                }
            }
        }
    }

    /// After a fault inside a record, picks the scan up at the next record
    /// (a `;` followed by `#id =`, or by `ENDSEC`), keeping the record as
    /// broken: its node, if its number was read, without its references.
    /// With no next record the file is truncated, and `fault` is the file's.
    fn recover(
        &mut self,
        graph: &mut Graph,
        mark: Mark,
        fault: StepError,
    ) -> Result<(), StepError> {
        // A record that ends early (its `;` missing) ends where the next
        // begins, not at the next `;`, which would swallow that one.
        let here = self.at
            + self.bytes[self.at..]
                .iter()
                .take_while(|b| b.is_ascii_whitespace())
                .count();
        let next = if here > mark.from && is_instance_start(&self.bytes[here..]) {
            Some(here)
        } else {
            next_record(self.bytes, mark.from + 1)
        };
        let Some(next) = next else {
            let message = if fault.message.contains("truncated") {
                fault.message
            } else {
                format!("{}: the file is truncated", fault.message)
            };
            return Err(StepError { message, ..fault });
        };
        let node = (graph.ids.len() > mark.nodes).then_some(mark.nodes);
        graph.targets.truncate(mark.refs);
        graph.target_lines.truncate(mark.refs);
        let record = &self.bytes[mark.from..next];
        let reason = fault
            .message
            .trim_end_matches(": the file is truncated")
            .to_string();
        graph.faults.push(Fault {
            node,
            class: class_of(record),
            reason,
            span: (mark.from, next),
            line: mark.line,
        });
        self.line = mark.line + record.iter().filter(|&&b| b == b'\n').count();
        self.at = next;
        self.entity = None;
        Ok(())
    }

    /// `#id = KEYWORD(...);` or the complex form `#id = (A(...) B(...));`.
    fn instance(&mut self, graph: &mut Graph) -> Result<(), StepError> {
        let (line, from) = (self.line, self.at);
        self.bump();
        let id = self.id()?;
        self.entity = Some(id);
        graph.ids.push(id);
        graph.lines.push(line);
        graph.offsets.push(from);
        graph.start.push(graph.targets.len());
        self.expect(b'=', "'=' after the instance name")?;
        self.blank()?;
        if self.peek() == Some(b'(') {
            self.bump();
            loop {
                self.blank()?;
                if self.peek() == Some(b')') {
                    self.bump();
                    break;
                }
                self.keyword()?;
                self.list(Some(graph))?;
            }
        } else {
            self.keyword()?;
            self.list(Some(graph))?;
        }
        self.expect(b';', "';' at the end of the instance")?;
        self.entity = None;
        Ok(())
    }

    fn id(&mut self) -> Result<u32, StepError> {
        let from = self.at;
        while matches!(self.peek(), Some(b) if b.is_ascii_digit()) {
            self.at += 1;
        }
        if from == self.at {
            return self.fail("'#' is not followed by an instance number");
        }
        let digits = std::str::from_utf8(&self.bytes[from..self.at]).unwrap_or("");
        match digits.parse::<u32>() {
            Ok(id) => Ok(id),
            Err(_) => self.fail(format!("instance number #{digits} is too large")),
        }
    }

    /// A parenthesised parameter list, nested lists and typed values inside;
    /// references are recorded in `graph`.
    fn list(&mut self, mut graph: Option<&mut Graph>) -> Result<(), StepError> {
        self.expect(b'(', "'('")?;
        let mut depth = 1usize;
        // Parameters are separated by commas (ISO 10303-21 §12.2.2): after
        // one, only `,` or `)` may come.
        let mut after_value = false;
        while depth > 0 {
            self.blank()?;
            let Some(b) = self.peek() else {
                return self.fail("a parameter list is never closed: the file is truncated");
            };
            if after_value && !matches!(b, b',' | b')' | b';') {
                return self.fail(format!(
                    "expected ',' or ')' after a parameter, found {}",
                    shown(b)
                ));
            }
            after_value = true;
            match b {
                b'(' => {
                    self.bump();
                    depth += 1;
                    after_value = false;
                }
                b')' => {
                    self.bump();
                    depth -= 1;
                }
                b',' => {
                    self.bump();
                    after_value = false;
                }
                b'$' | b'*' => {
                    self.bump();
                }
                b'\'' => self.string()?,
                b'"' => self.binary()?,
                b'.' if matches!(self.bytes.get(self.at + 1), Some(c) if c.is_ascii_alphabetic()) => {
                    self.enumeration()?
                }
                b'#' => {
                    let line = self.line;
                    self.bump();
                    let id = self.id()?;
                    if let Some(g) = graph.as_deref_mut() {
                        g.targets.push(id);
                        g.target_lines.push(line);
                    }
                }
                b'+' | b'-' | b'.' | b'0'..=b'9' => self.number()?,
                b if b.is_ascii_alphabetic() || b == b'!' => {
                    // A typed value: KEYWORD(...), its list read by this loop.
                    self.keyword()?;
                    self.blank()?;
                    if self.peek() != Some(b'(') {
                        return self.fail(
                            "a keyword inside a parameter list must be a typed value 'NAME(...)'",
                        );
                    }
                    after_value = false;
                }
                b';' => return self.fail("the record ends with a parameter list still open"),
                other => {
                    return self.fail(format!("unexpected {} in a parameter list", shown(other)));
                }
            }
        }
        Ok(())
    }

    /// `'...'`, a quote written twice inside.
    fn string(&mut self) -> Result<(), StepError> {
        let line = self.line;
        self.bump();
        loop {
            match self.bump() {
                Some(b'\'') if self.peek() == Some(b'\'') => {
                    self.bump();
                }
                Some(b'\'') => return Ok(()),
                Some(_) => {}
                None => {
                    return Err(StepError {
                        line,
                        entity: self.entity,
                        message: "a string is never closed: the file is truncated".into(),
                    });
                }
            }
        }
    }

    fn binary(&mut self) -> Result<(), StepError> {
        self.bump();
        while matches!(self.peek(), Some(b) if b.is_ascii_hexdigit()) {
            self.bump();
        }
        if self.bump() != Some(b'"') {
            return self.fail("a binary value must be hexadecimal digits between '\"'");
        }
        Ok(())
    }

    fn enumeration(&mut self) -> Result<(), StepError> {
        self.bump();
        while matches!(self.peek(), Some(b) if b.is_ascii_alphanumeric() || b == b'_') {
            self.bump();
        }
        if self.bump() != Some(b'.') {
            return self.fail("an enumeration value must end with '.'");
        }
        Ok(())
    }

    fn number(&mut self) -> Result<(), StepError> {
        let from = self.at;
        while matches!(self.peek(), Some(b) if b.is_ascii_digit() || matches!(b, b'+' | b'-' | b'.' | b'E' | b'e'))
        {
            self.bump();
        }
        let text = std::str::from_utf8(&self.bytes[from..self.at]).unwrap_or("");
        // STEP writes `1.` for 1.0, which Rust's parser takes as well.
        if text.parse::<f64>().is_err() {
            return self.fail(format!("'{text}' is not a number"));
        }
        Ok(())
    }
}

/// Where a record starts: the scan's place and how much of the graph
/// stood before it, to roll back to.
struct Mark {
    from: usize,
    line: usize,
    nodes: usize,
    refs: usize,
}

impl Mark {
    fn of(scan: &Scanner, graph: &Graph) -> Mark {
        Mark {
            from: scan.at,
            line: scan.line,
            nodes: graph.ids.len(),
            refs: graph.targets.len(),
        }
    }
}

/// The offset of the next record at or after `from`: just past a `;` and
/// white space, where `#digits =` or `ENDSEC` begins.
fn next_record(bytes: &[u8], from: usize) -> Option<usize> {
    let mut i = from;
    while i < bytes.len() {
        if bytes[i] == b';' {
            let mut j = i + 1;
            while j < bytes.len() && bytes[j].is_ascii_whitespace() {
                j += 1;
            }
            if bytes[j..].starts_with(b"ENDSEC") || is_instance_start(&bytes[j..]) {
                return Some(j);
            }
        }
        i += 1;
    }
    None
}

/// Whether `bytes` opens with `#digits =`.
fn is_instance_start(bytes: &[u8]) -> bool {
    let Some(rest) = bytes.strip_prefix(b"#") else {
        return false;
    };
    let digits = rest.iter().take_while(|b| b.is_ascii_digit()).count();
    digits > 0
        && rest[digits..]
            .iter()
            .find(|b| !b.is_ascii_whitespace())
            .is_some_and(|&b| b == b'=')
}

/// The class keyword of a record's text `#id = KEYWORD(...`, or empty.
fn class_of(record: &[u8]) -> String {
    let after = record
        .iter()
        .position(|&b| b == b'=')
        .map_or(&record[..0], |at| &record[at + 1..]);
    let word: Vec<u8> = after
        .iter()
        .skip_while(|b| b.is_ascii_whitespace())
        .take_while(|b| b.is_ascii_alphanumeric() || **b == b'_')
        .copied()
        .collect();
    String::from_utf8(word).unwrap_or_default()
}

fn shown(b: u8) -> String {
    if b.is_ascii_graphic() {
        format!("'{}'", b as char)
    } else {
        format!("byte 0x{b:02x}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file(data: &str) -> String {
        format!(
            "ISO-10303-21;\nHEADER;\nFILE_DESCRIPTION(('ViewDefinition [x]'),'2;1');\nFILE_SCHEMA(('IFC4'));\nENDSEC;\nDATA;\n{data}\nENDSEC;\nEND-ISO-10303-21;\n"
        )
    }

    /// The one broken record of `data`, which must be a file apart from it.
    fn broken(data: &str) -> BrokenRecord {
        let checked = check(&file(data)).unwrap_or_else(|e| panic!("{data}: {e}"));
        match &checked.broken[..] {
            [one] => one.clone(),
            many => panic!("{data}: {many:?}"),
        }
    }

    #[test]
    fn well_formed_files_pass() {
        let ok = file(
            "#1=IFCCARTESIANPOINT((0.,1.5E-3,-2.));\n/* a note */\n#2=IFCLABEL('it''s');\n#3=IFCTHING(#1,$,*,.T.,(#1,#2),IFCREAL(1.),\"0FF\");\n#4=(A(#3)B());",
        );
        let checked = check(&ok).unwrap();
        assert_eq!(
            checked.summary,
            Summary {
                entities: 4,
                references: 4
            }
        );
        assert!(checked.broken.is_empty());
        assert!(matches!(checked.sanitized(&ok), Cow::Borrowed(_)));
    }

    #[test]
    fn broken_records_name_their_line_and_entity() {
        let dangling = broken("#1=IFCA(#2);\n#2=IFCB(#3);");
        assert_eq!((dangling.line, dangling.entity), (8, Some(2)));
        assert_eq!(dangling.class, "IFCB");
        assert!(dangling.reason.contains("#3"), "{dangling}");
        let syntax = broken("#1=IFCA(1.0);\n#2=IFCB(1.0 ?);\n#3=IFCC(#1);");
        assert_eq!((syntax.line, syntax.entity), (8, Some(2)));
        assert!(syntax.reason.contains("'?'"), "{syntax}");
        let unclosed = broken("#1=IFCA('open);\n#2=IFCB(1.);");
        assert_eq!((unclosed.line, unclosed.entity), (7, Some(1)));
        assert!(!unclosed.reason.contains("truncated"), "{unclosed}");
        let number = broken("#1=IFCA(1.2.3);");
        assert!(number.reason.contains("1.2.3"), "{number}");
        let comma = broken("#1=IFCA(#2 .X.);\n#2=IFCB();");
        assert!(comma.reason.contains("expected ','"), "{comma}");
        let twice_open = broken("#1=IFCA((1.,2.);\n#2=IFCB();");
        assert!(twice_open.reason.contains("still open"), "{twice_open}");
        let no_name = broken("IFCA(1.);");
        assert_eq!(no_name.entity, None);
        assert!(no_name.reason.contains("entity instance"), "{no_name}");
        let big = broken("#99999999999=IFCA(1.);");
        assert!(big.reason.contains("too large"), "{big}");
    }

    #[test]
    fn cycles_and_twins_are_broken_and_spread_to_their_referrers() {
        let text = file("#1=IFCA(#2);\n#2=IFCB(#3);\n#3=IFCC(#1);\n#4=IFCD(#2);\n#5=IFCE();");
        let checked = check(&text).unwrap();
        assert_eq!(checked.broken.len(), 3, "{:?}", checked.broken);
        let shown = checked.broken[0].to_string();
        assert!(shown.contains("#1 → #2 → #3 → #1"), "{shown}");
        assert!(checked.fault_under(4).is_some(), "#4 refers into the cycle");
        assert!(checked.fault_under(5).is_none());
        let twice = check(&file("#1=IFCA(1.);\n#1=IFCB(2.);\n#2=IFCC(#1);")).unwrap();
        assert_eq!(twice.broken.len(), 2, "{:?}", twice.broken);
        assert!(
            twice.broken[1].reason.contains("line 7"),
            "{:?}",
            twice.broken
        );
        assert!(twice.fault_under(2).is_some());
    }

    #[test]
    fn sanitizing_blanks_broken_records_and_keeps_lines() {
        let text = file("#1=IFCA(1.);\n#2=IFCB(1.0 ?);\n#3=IFCC(#2,'é');");
        let checked = check(&text).unwrap();
        let clean = checked.sanitized(&text);
        assert_eq!(clean.len(), text.len());
        assert_eq!(clean.lines().count(), text.lines().count());
        assert!(!clean.contains("IFCB") && clean.contains("#3=IFCC(#2,'é');"));
        assert_eq!(checked.fault_under(3).unwrap().entity, Some(2));
        assert_eq!(checked.line_of(3), Some(9));
    }

    #[test]
    fn truncation_is_named() {
        let whole = file("#1=IFCA(#2);\n#2=IFCB(3.);");
        for cut in 1..whole.len() - 1 {
            let Err(e) = check(&whole[..cut]) else {
                panic!("a prefix of {cut} bytes passed");
            };
            assert!(e.line >= 1, "{e}");
        }
        let e = check(&whole[..whole.rfind("ENDSEC").unwrap()]).unwrap_err();
        assert!(e.message.contains("truncated"), "{e}");
        let cut = check(&whole[..whole.find("3.").unwrap()]).unwrap_err();
        assert!(cut.message.contains("truncated"), "{cut}");
        assert_eq!(cut.entity, Some(2));
    }
}
