//! How deep a YAML text nests, measured in one linear pass before it is
//! parsed. The YAML parser's cost grows with the square of the nesting
//! (a 450-byte zip holding a `map.yaml` nested 100,000 deep took 65 s), so a
//! map YAML nesting past [`MAX_YAML_DEPTH`] is refused before the parser
//! sees it.

/// The deepest nesting a map YAML may have. A map YAML is flat: a mapping
/// whose deepest value, `origin`, is one flow or block sequence (depth 2);
/// the rest is room for extra keys a tool may add.
pub const MAX_YAML_DEPTH: usize = 16;

/// The deepest nesting in `text`: open flow collections (`[`, `{`), plus
/// block indentation levels, plus the block indicators (`- `, `? `) that
/// open a line's content. Quoted scalars and comments are skipped. It may
/// over-count (a refusal is then a map YAML no tool writes), never
/// under-count: whatever nests, one of the three counts it.
pub fn yaml_depth(text: &str) -> usize {
    let mut scan = Scan::default();
    for line in text.lines() {
        scan.line(line.as_bytes());
    }
    scan.deepest
}

#[derive(Default)]
struct Scan {
    deepest: usize,
    flow: usize,
    /// Indentation widths of the open block levels, increasing.
    indents: Vec<usize>,
    /// The quote a quoted scalar spanning lines is open with.
    quote: Option<u8>,
    /// The block depth of the line a flow collection or quote spanning
    /// lines opened on.
    base: usize,
}

impl Scan {
    fn line(&mut self, line: &[u8]) {
        let mut i = 0;
        let mut base = self.base;
        if self.flow == 0 && self.quote.is_none() {
            let indent = line.iter().take_while(|b| **b == b' ').count();
            if indent == line.len() || line[indent] == b'#' {
                return;
            }
            while self.indents.last().is_some_and(|&w| w > indent) {
                self.indents.pop();
            }
            if self.indents.last().is_none_or(|&w| w < indent) {
                self.indents.push(indent);
            }
            i = indent;
            base = self.indents.len() - 1;
            while i < line.len()
                && matches!(line[i], b'-' | b'?')
                && line.get(i + 1).is_none_or(|b| *b == b' ')
            {
                base += 1;
                i += 1;
                while i < line.len() && line[i] == b' ' {
                    i += 1;
                }
            }
            self.base = base;
        }
        self.deepest = self.deepest.max(base + self.flow);
        self.rest(line, i, base);
    }

    /// The line from byte `i` on: quotes, comments and flow brackets.
    fn rest(&mut self, line: &[u8], mut i: usize, base: usize) {
        while i < line.len() {
            let b = line[i];
            match self.quote {
                Some(b'\'') if b == b'\'' => {
                    if line.get(i + 1) == Some(&b'\'') {
                        i += 1;
                    } else {
                        self.quote = None;
                    }
                }
                Some(b'"') if b == b'\\' => i += 1,
                Some(q) if b == q => self.quote = None,
                Some(_) => {}
                None => match b {
                    b'#' if i == 0 || line[i - 1] == b' ' || line[i - 1] == b'\t' => return,
                    b'\'' | b'"' if i == 0 || b" \t[{,:".contains(&line[i - 1]) => {
                        self.quote = Some(b);
                    }
                    b'[' | b'{' => {
                        self.flow += 1;
                        self.deepest = self.deepest.max(base + self.flow);
                    }
                    b']' | b'}' => self.flow = self.flow.saturating_sub(1),
                    _ => {}
                },
            }
            i += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_map_yaml_is_shallow() {
        let flow = "image: map.pgm\nresolution: 0.05\norigin: [-1.0, 2.0, 0.0]\nnegate: 0\n";
        assert_eq!(yaml_depth(flow), 1);
        let block = "image: map.pgm # the image\norigin:\n  - -1.0\n  - 2.0\n  - 0.0\n";
        assert_eq!(yaml_depth(block), 2);
    }

    #[test]
    fn every_way_to_nest_is_counted() {
        let n = 100_000;
        assert_eq!(
            yaml_depth(&format!("a: {}{}", "[".repeat(n), "]".repeat(n))),
            n
        );
        assert_eq!(yaml_depth(&format!("a: {}", "{b: ".repeat(n))), n);
        assert_eq!(yaml_depth(&format!("{}x", "- ".repeat(n))), n);
        let indented: String = (0..40)
            .map(|k| format!("{}k{k}:\n", " ".repeat(k)))
            .collect();
        assert_eq!(yaml_depth(&indented), 39);
    }

    #[test]
    fn quotes_and_comments_are_not_nesting() {
        assert_eq!(
            yaml_depth("image: '[[[['\nx: \"{{\\\"[[\"\n# [[[[\ny: don't [a]\n"),
            1
        );
    }
}
