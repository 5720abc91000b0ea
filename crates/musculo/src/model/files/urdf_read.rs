//! Reading `<stem>.urdf` through `urdf-rs`, and finding lines for its errors.
//!
//! [`urdf_rs::read_from_string`] gives the values but no positions, so every error is placed by a
//! separate search of the text ([`Text`]): the top-level `<link>`/`<joint>` with the offending name,
//! then the sub-element (`<inertial>` → `<mass>`, `<origin>`, `<limit>` …) and the attribute holding
//! the value. When `urdf-rs` itself refuses the file, a syntax error carries its line; for any other
//! refusal (a missing element or attribute, an unknown joint type, a word where a number belongs)
//! each top-level element is read alone to find the one refused, and its message is matched against
//! that element's text.

use super::*;

/// A byte range of the URDF text: one element from its `<` to just past its end tag (or `/>`).
#[derive(Clone, Copy, Debug)]
pub(super) struct Span {
    start: usize,
    end: usize,
}

/// The URDF text, searched for where elements and attributes are (comments skipped).
pub(super) struct Text<'a> {
    text: &'a str,
    /// `<!-- … -->` byte ranges.
    comments: Vec<(usize, usize)>,
}

impl<'a> Text<'a> {
    pub(super) fn new(text: &'a str) -> Text<'a> {
        let mut comments = Vec::new();
        let mut from = 0;
        while let Some(i) = text[from..].find("<!--") {
            let start = from + i;
            let end = text[start + 4..]
                .find("-->")
                .map_or(text.len(), |e| start + 4 + e + 3);
            comments.push((start, end));
            from = end;
        }
        Text { text, comments }
    }

    /// 1-based line of byte `offset`.
    pub(super) fn line(&self, offset: usize) -> usize {
        self.text[..offset.min(self.text.len())]
            .matches('\n')
            .count()
            + 1
    }

    fn in_comment(&self, offset: usize) -> bool {
        self.comments
            .iter()
            .any(|&(s, e)| s <= offset && offset < e)
    }

    /// Start offsets of the `<tag` start tags in `from..to`, outside comments.
    fn starts(&self, tag: &str, from: usize, to: usize) -> Vec<usize> {
        let open = format!("<{tag}");
        let mut out = Vec::new();
        let mut at = from;
        while let Some(i) = self.text[at..to].find(&open) {
            let p = at + i;
            at = p + open.len();
            let next = self.text[at..].chars().next();
            if matches!(next, Some(c) if c.is_whitespace() || c == '>' || c == '/')
                && !self.in_comment(p)
            {
                out.push(p);
            }
        }
        out
    }

    /// Offset just past the `>` of the start tag at `start` (quotes respected), and whether it is
    /// self-closing.
    fn start_tag_end(&self, start: usize) -> (usize, bool) {
        let bytes = self.text.as_bytes();
        let mut quote = None;
        for (i, &b) in bytes.iter().enumerate().skip(start) {
            match (quote, b) {
                (Some(q), _) if b == q => quote = None,
                (Some(_), _) => {}
                (None, b'"' | b'\'') => quote = Some(b),
                (None, b'>') => return (i + 1, i > 0 && bytes[i - 1] == b'/'),
                _ => {}
            }
        }
        (self.text.len(), false)
    }

    /// The element whose start tag `<tag` is at `start`.
    fn element(&self, tag: &str, start: usize) -> Span {
        let (tag_end, empty) = self.start_tag_end(start);
        if empty {
            return Span {
                start,
                end: tag_end,
            };
        }
        // The matching end tag, counting nested elements of the same name.
        let close = format!("</{tag}");
        let mut depth = 1;
        let mut at = tag_end;
        loop {
            let next_close = self.text[at..].find(&close).map(|i| at + i);
            let Some(c) = next_close else {
                return Span {
                    start,
                    end: self.text.len(),
                };
            };
            let after = self.text[c + close.len()..].chars().next();
            if self.in_comment(c) || !matches!(after, Some(ch) if ch.is_whitespace() || ch == '>') {
                at = c + close.len();
                continue;
            }
            for o in self.starts(tag, at, c) {
                if !self.start_tag_end(o).1 {
                    depth += 1;
                }
            }
            depth -= 1;
            let end = self.text[c..]
                .find('>')
                .map_or(self.text.len(), |i| c + i + 1);
            if depth == 0 {
                return Span { start, end };
            }
            at = end;
        }
    }

    /// The value of attribute `key` of the element's start tag, with its offset.
    pub(super) fn attr(&self, el: Span, key: &str) -> Option<(usize, &'a str)> {
        let tag = &self.text[el.start..self.start_tag_end(el.start).0];
        let mut rest = tag.trim_start_matches('<');
        rest = rest.trim_start_matches(|c: char| !c.is_whitespace() && c != '>' && c != '/');
        let mut consumed = tag.len() - rest.len();
        loop {
            let trimmed = rest.trim_start();
            consumed += rest.len() - trimmed.len();
            rest = trimmed;
            let eq = rest.find('=')?;
            let name = rest[..eq].trim();
            let after = rest[eq + 1..].trim_start();
            let q = after.chars().next()?;
            if q != '"' && q != '\'' {
                return None;
            }
            let value_at = consumed + (rest.len() - after.len()) + 1;
            let len = after[1..].find(q)?;
            let value = &tag[value_at..value_at + len];
            if name == key {
                return Some((el.start + value_at, value));
            }
            let skip = value_at + len + 1 - consumed;
            consumed += skip;
            rest = &rest[skip..];
        }
    }

    /// The tag name of the element.
    fn tag(&self, el: Span) -> &'a str {
        let t = &self.text[el.start + 1..];
        let n = t
            .find(|c: char| c.is_whitespace() || c == '>' || c == '/')
            .unwrap_or(t.len());
        &t[..n]
    }

    /// The `n`-th (0-based) `<tag name="name">` of the document.
    pub(super) fn named(&self, tag: &str, name: &str, n: usize) -> Option<Span> {
        let start = self
            .starts(tag, 0, self.text.len())
            .into_iter()
            .filter(|&s| {
                self.attr(Span { start: s, end: s }, "name")
                    .is_some_and(|a| unescape(a.1) == name)
            })
            .nth(n)?;
        Some(self.element(tag, start))
    }

    /// The `n`-th (0-based) `<tag>` inside `within`, at any depth.
    pub(super) fn child(&self, within: Span, tag: &str, n: usize) -> Option<Span> {
        let (from, _) = self.start_tag_end(within.start);
        self.starts(tag, from.min(within.end), within.end)
            .get(n)
            .map(|&s| self.element(tag, s))
    }

    /// Every top-level `<link>` and `<joint>`, in document order.
    fn top_level(&self) -> Vec<Span> {
        let mut out: Vec<Span> = ["link", "joint"]
            .iter()
            .flat_map(|t| {
                self.starts(t, 0, self.text.len())
                    .into_iter()
                    .map(|s| self.element(t, s))
            })
            .collect();
        out.sort_by_key(|s| s.start);
        out
    }
}

/// The URDF as read by `urdf-rs`, with its file and text for error messages.
pub(super) struct Urdf<'a> {
    pub(super) path: PathBuf,
    pub(super) text: Text<'a>,
}

impl Urdf<'_> {
    /// An error about the element `el` (its tag, `name` and line).
    pub(super) fn err(&self, el: Span, message: impl Into<String>) -> ModelError {
        ModelError::Element {
            path: self.path.clone(),
            line: self.text.line(el.start),
            element: self.text.tag(el).to_string(),
            name: self
                .text
                .attr(el, "name")
                .map(|a| a.1.to_string())
                .unwrap_or_default(),
            message: message.into(),
        }
    }

    /// An error at the start of the document (when nothing better is found).
    fn err_top(&self, message: impl Into<String>) -> ModelError {
        ModelError::Xml {
            path: self.path.clone(),
            line: 1,
            message: message.into(),
        }
    }

    /// The `n`-th `<tag name="name">` (the document's first line when not found, which cannot
    /// happen for names `urdf-rs` read).
    pub(super) fn named(&self, tag: &str, name: &str, n: usize) -> Span {
        self.text
            .named(tag, name, n)
            .unwrap_or(Span { start: 0, end: 0 })
    }

    /// The element reached from `el` through the tags `path` (first of each), or the deepest one found.
    pub(super) fn sub(&self, el: Span, path: &[&str]) -> Span {
        let mut at = el;
        for tag in path {
            match self.text.child(at, tag, 0) {
                Some(c) => at = c,
                None => break,
            }
        }
        at
    }

    /// `v` if finite, else an error naming the attribute `key` of `el` and its text (a NaN or an
    /// infinity is refused here, naming the URDF line, rather than by the model validation, which
    /// cannot tell which file a value came from; `urdf-rs` reads `NaN` and `inf` as numbers).
    pub(super) fn finite(&self, el: Span, key: &str, v: f64) -> Result<f64, ModelError> {
        if v.is_finite() {
            return Ok(v);
        }
        let shown = self
            .text
            .attr(el, key)
            .map_or(v.to_string(), |a| a.1.into());
        Err(self.err(
            el,
            format!("attribute `{key}` = `{shown}` is not a finite number"),
        ))
    }

    /// `v` if all three are finite, else an error naming the attribute `key` of `el`. `urdf-rs`
    /// drops the words of a vector that are not numbers, so the attribute must have three words.
    pub(super) fn finite3(&self, el: Span, key: &str, v: [f64; 3]) -> Result<[f64; 3], ModelError> {
        let text = self.text.attr(el, key).map(|a| a.1);
        if let Some(t) = text
            && t.split_whitespace().count() != 3
        {
            return Err(self.err(el, format!("attribute `{key}` = `{t}` is not 3 numbers")));
        }
        if v.iter().all(|x| x.is_finite()) {
            return Ok(v);
        }
        let shown = text.map_or(fmt3(v), String::from);
        Err(self.err(
            el,
            format!("attribute `{key}` = `{shown}` is not 3 finite numbers"),
        ))
    }

    /// The `<origin>` of `el` (identity when absent) as (xyz, rpy), checked finite.
    pub(super) fn origin(
        &self,
        el: Span,
        pose: &urdf_rs::Pose,
    ) -> Result<([f64; 3], [f64; 3]), ModelError> {
        let o = self.sub(el, &["origin"]);
        Ok((
            self.finite3(o, "xyz", pose.xyz.0)?,
            self.finite3(o, "rpy", pose.rpy.0)?,
        ))
    }

    /// Reads the text with `urdf-rs`; a refusal is reported with the line found in the text.
    pub(super) fn read(&self) -> Result<urdf_rs::Robot, ModelError> {
        let (path, text) = (self.path.as_path(), self.text.text);
        // `urdf-rs` does not check the root's name.
        let root = text.match_indices('<').map(|(i, _)| i).find(|&i| {
            !text[i..].starts_with("<?") && !text[i..].starts_with("<!") && !self.text.in_comment(i)
        });
        if let Some(r) = root
            && self.text.tag(Span { start: r, end: r }) != "robot"
        {
            let el = self
                .text
                .element(self.text.tag(Span { start: r, end: r }), r);
            return Err(self.err(el, "expected the root element <robot>"));
        }
        let e = match urdf_rs::read_from_string(text) {
            Ok(robot) => return Ok(robot),
            // serde's messages for custom errors start with `custom: `.
            Err(e) => one_line(&e.to_string()).replacen("custom: ", "", 1),
        };
        // Syntax errors: `Parse error; Line: N, Column: C, Reason: R` (RustyXML), or without a line
        // (mismatched end tags), which the `.osim` reader's XML parser places.
        if let Some(rest) = e.strip_prefix("Parse error; Line: ") {
            let line = rest
                .split(',')
                .next()
                .and_then(|l| l.trim().parse().ok())
                .unwrap_or(1);
            let reason = rest.split("Reason: ").nth(1).unwrap_or(rest);
            return Err(ModelError::Xml {
                path: path.to_path_buf(),
                line,
                message: reason.to_string(),
            });
        }
        crate::osim::xml::parse(path, text)?;
        // Find the top-level element refused on its own.
        let robot_tag = match self.text.starts("robot", 0, text.len()).first() {
            Some(&r) => &text[r..self.text.start_tag_end(r).0],
            None => "<robot>",
        };
        let robot_tag = robot_tag.trim_end_matches("/>").trim_end_matches('>');
        let Some(el) = self.text.top_level().into_iter().find(|el| {
            let alone = format!("{robot_tag}>{}</robot>", &text[el.start..el.end]);
            urdf_rs::read_from_string(&alone).is_err()
        }) else {
            return Err(self.err_top(format!("urdf-rs: {e}")));
        };
        let (at, detail) = self.culprit(el, &e);
        Err(self.err(at, format!("urdf-rs: {e}{detail}")))
    }

    /// The sub-element of `el` that `urdf-rs`'s message `e` is about (or `el` itself), and the
    /// attribute when the message does not name it.
    fn culprit(&self, el: Span, e: &str) -> (Span, String) {
        let all =
            |tag: &str| -> Vec<Span> { (0..).map_while(|n| self.text.child(el, tag, n)).collect() };
        let quoted = |open: &str, close: char| -> Option<&str> {
            let i = e.find(open)? + open.len();
            e[i..].find(close).map(|j| &e[i..i + j])
        };
        // `missing field `velocity``: the first element owning that attribute that lacks it.
        if let Some(field) = quoted("missing field `", '`') {
            let owners: &[&str] = match field {
                "value" => &["mass"],
                "ixx" | "ixy" | "ixz" | "iyy" | "iyz" | "izz" => &["inertia"],
                "velocity" => &["limit"],
                "link" => &["parent", "child"],
                "radius" => &["sphere", "cylinder", "capsule"],
                "length" => &["cylinder", "capsule"],
                "size" => &["box"],
                "filename" => &["mesh"],
                "joint" => &["mimic"],
                "xyz" => &["axis"],
                "mass" | "inertia" => &["inertial"],
                "geometry" => &["collision", "visual"],
                _ => &[],
            };
            let lacking = owners.iter().flat_map(|t| all(t)).find(|&o| {
                if matches!(field, "mass" | "inertia" | "geometry") {
                    self.text.child(o, field, 0).is_none()
                } else {
                    self.text.attr(o, field).is_none()
                }
            });
            return (lacking.unwrap_or(el), String::new());
        }
        // `unknown variant `ball``: the element with that attribute value (a joint type), or the
        // element of that name (a geometry).
        if let Some(word) = quoted("unknown variant `", '`') {
            let needle = [format!("\"{word}\""), format!("'{word}'")];
            let tag = &self.text.text[el.start..self.text.start_tag_end(el.start).0];
            let at = if needle.iter().any(|n| tag.contains(n.as_str())) {
                el
            } else {
                self.text.child(el, word, 0).unwrap_or(el)
            };
            return (at, String::new());
        }
        // `… for [1 2]` (a vector of the wrong length): the element with that attribute value.
        let value = quoted("for [", ']');
        // Otherwise (a number that does not parse): the first element with an attribute whose words
        // are not all numbers, among those that hold numbers.
        let numeric: &[(&str, &[&str])] = &[
            ("origin", &["xyz", "rpy"]),
            ("mass", &["value"]),
            ("inertia", &["ixx", "ixy", "ixz", "iyy", "iyz", "izz"]),
            ("axis", &["xyz"]),
            ("limit", &["lower", "upper", "effort", "velocity"]),
            ("sphere", &["radius"]),
            ("mimic", &["multiplier", "offset"]),
            ("dynamics", &["damping", "friction"]),
        ];
        for (tag, keys) in numeric {
            for c in all(tag) {
                for k in *keys {
                    let Some((_, v)) = self.text.attr(c, k) else {
                        continue;
                    };
                    let bad = match value {
                        Some(want) => v == want,
                        None => v.split_whitespace().any(|w| w.parse::<f64>().is_err()),
                    };
                    if bad {
                        let detail = match value {
                            Some(_) => String::new(),
                            None => format!(" (attribute `{k}` = `{v}`)"),
                        };
                        return (c, detail);
                    }
                }
            }
        }
        (el, String::new())
    }
}

/// An attribute value with XML's predefined entities resolved (as `urdf-rs` gives names).
fn unescape(v: &str) -> String {
    v.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&apos;", "'")
        .replace("&amp;", "&")
}

/// `s` on one line.
fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// The URDF name of a joint type.
pub(super) fn joint_type_name(t: &urdf_rs::JointType) -> &'static str {
    use urdf_rs::JointType as T;
    match t {
        T::Revolute => "revolute",
        T::Continuous => "continuous",
        T::Prismatic => "prismatic",
        T::Fixed => "fixed",
        T::Floating => "floating",
        T::Planar => "planar",
        T::Spherical => "spherical",
    }
}
