//! Parser for the ASP fact format of a knowledge base.
//!
//! Accepts the paper's Figure 4 (`joint(1..5).`, `angle/1`, `isLinked/2`,
//! `time(0..timemax).`, `hasAngle/3`, `goal/2`, `#const granularity = G.`,
//! `#const timemax = T.`, `%` and `%* … *%` comments, several facts per line)
//! and the CAP benchmark variant (`angles/1`, goals written as
//! `:- not hasAngle(J,A,timemax).`).
//!
//! It is a fact reader, not a grounder: rules, variables, pools and arithmetic
//! are rejected with the position and what was expected. Unknown predicates and
//! wrong arities are errors, never silently dropped.

use std::collections::HashMap;
use std::path::Path;

use crate::kb::{KnowledgeBase, TimeBound, TimeRange};

/// A located parse error: `origin:line:column: message`.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{origin}:{line}:{column}: {message}")]
pub struct ParseError {
    pub origin: String,
    pub line: usize,
    pub column: usize,
    pub message: String,
}

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Ident(String),
    Variable(String),
    Int(i64),
    /// A number with a fractional part, as written (`37.5`).
    Decimal(String),
    LParen,
    RParen,
    Comma,
    Dot,
    DotDot,
    If,
    Const,
    Eq,
    Other(char),
}

impl Tok {
    fn describe(&self) -> String {
        match self {
            Tok::Ident(s) => format!("name `{s}`"),
            Tok::Variable(s) => format!("variable `{s}`"),
            Tok::Int(i) => format!("number `{i}`"),
            Tok::Decimal(d) => format!("number `{d}`"),
            Tok::LParen => "`(`".into(),
            Tok::RParen => "`)`".into(),
            Tok::Comma => "`,`".into(),
            Tok::Dot => "`.`".into(),
            Tok::DotDot => "`..`".into(),
            Tok::If => "`:-`".into(),
            Tok::Const => "`#const`".into(),
            Tok::Eq => "`=`".into(),
            Tok::Other(c) if c.is_control() || c.is_whitespace() => format!("character {c:?}"),
            Tok::Other(c) => format!("`{c}`"),
        }
    }
}

#[derive(Clone, Copy, Debug)]
struct Pos {
    line: usize,
    column: usize,
}

struct Lexer<'a> {
    chars: std::iter::Peekable<std::str::CharIndices<'a>>,
    text: &'a str,
    line: usize,
    column: usize,
}

impl<'a> Lexer<'a> {
    fn new(text: &'a str) -> Self {
        Self {
            chars: text.char_indices().peekable(),
            text,
            line: 1,
            column: 1,
        }
    }

    fn bump(&mut self) -> Option<char> {
        let (_, c) = self.chars.next()?;
        if c == '\n' {
            self.line += 1;
            self.column = 1;
        } else {
            self.column += 1;
        }
        Some(c)
    }

    fn peek(&mut self) -> Option<char> {
        self.chars.peek().map(|&(_, c)| c)
    }

    /// Consumes a run of digits; the byte offset after it (`end` when there is none).
    fn digits(&mut self, mut end: usize) -> usize {
        while let Some(&(i, ch)) = self.chars.peek() {
            if !ch.is_ascii_digit() {
                break;
            }
            end = i + 1;
            self.bump();
        }
        end
    }

    fn pos(&self) -> Pos {
        Pos {
            line: self.line,
            column: self.column,
        }
    }

    /// All tokens with their start positions.
    fn tokens(mut self) -> Result<Vec<(Tok, Pos)>, (Pos, String)> {
        let mut out = Vec::new();
        loop {
            while self.peek().is_some_and(char::is_whitespace) {
                self.bump();
            }
            let pos = self.pos();
            let Some(c) = self.peek() else { break };
            if c == '%' {
                self.bump();
                if self.peek() == Some('*') {
                    self.bump();
                    let mut prev = ' ';
                    loop {
                        match self.bump() {
                            Some('%') if prev == '*' => break,
                            Some(ch) => prev = ch,
                            None => return Err((pos, "unterminated `%*` block comment".into())),
                        }
                    }
                } else {
                    while self.peek().is_some_and(|ch| ch != '\n') {
                        self.bump();
                    }
                }
                continue;
            }
            let tok = if c.is_ascii_digit() || c == '-' {
                let start = self.chars.peek().map(|&(i, _)| i).unwrap_or(0);
                self.bump();
                if c == '-' && !self.peek().is_some_and(|ch| ch.is_ascii_digit()) {
                    Tok::Other('-')
                } else {
                    let end = self.digits(start + 1);
                    let digits = &self.text[start..end];
                    // `37.5`: a '.' followed by a digit continues the number
                    // (`1..5` and a fact's closing `.` do not).
                    let mut ahead = self.chars.clone();
                    let decimal = matches!(ahead.next(), Some((_, '.')))
                        && ahead.next().is_some_and(|(_, ch)| ch.is_ascii_digit());
                    if decimal {
                        self.bump();
                        let end = self.digits(end + 1);
                        Tok::Decimal(self.text[start..end].to_string())
                    } else {
                        let value = digits
                            .parse::<i64>()
                            .map_err(|_| (pos, format!("number `{digits}` is out of range")))?;
                        Tok::Int(value)
                    }
                }
            } else if c.is_alphabetic() || c == '_' {
                let mut word = String::new();
                while let Some(ch) = self.peek() {
                    if !(ch.is_alphanumeric() || ch == '_' || ch == '\'') {
                        break;
                    }
                    word.push(ch);
                    self.bump();
                }
                if word.starts_with(|ch: char| ch.is_uppercase() || ch == '_') {
                    Tok::Variable(word)
                } else {
                    Tok::Ident(word)
                }
            } else {
                self.bump();
                match c {
                    '(' => Tok::LParen,
                    ')' => Tok::RParen,
                    ',' => Tok::Comma,
                    '=' => Tok::Eq,
                    '.' if self.peek() == Some('.') => {
                        self.bump();
                        Tok::DotDot
                    }
                    '.' => Tok::Dot,
                    ':' if self.peek() == Some('-') => {
                        self.bump();
                        Tok::If
                    }
                    '#' => {
                        let mut word = String::new();
                        while let Some(ch) = self.peek().filter(|ch| ch.is_alphanumeric()) {
                            word.push(ch);
                            self.bump();
                        }
                        if word == "const" {
                            Tok::Const
                        } else {
                            return Err((
                                pos,
                                format!("unsupported directive `#{word}`: only `#const` is allowed"),
                            ));
                        }
                    }
                    other => Tok::Other(other),
                }
            };
            out.push((tok, pos));
        }
        Ok(out)
    }
}

/// A term as written: evaluated once every `#const` is known.
#[derive(Clone, Debug)]
enum Term {
    Int(i64),
    Decimal(String, Pos),
    Const(String, Pos),
    Range(Box<Term>, Box<Term>),
}

#[derive(Debug)]
struct Atom {
    name: String,
    args: Vec<(Term, Pos)>,
    pos: Pos,
}

enum Statement {
    Fact(Atom),
    /// `:- not hasAngle(J,A,timemax).`
    GoalConstraint(Atom),
    Const(String, i64, Pos),
}

struct Parser<'a> {
    toks: Vec<(Tok, Pos)>,
    i: usize,
    origin: &'a str,
    end: Pos,
}

/// Most values one range may have, and all ranges of a file together: the
/// parser's time and memory stay bounded whatever the input.
const MAX_RANGE: i64 = 1_000_000;
const MAX_EXPANDED: u64 = 4_000_000;

type PResult<T> = Result<T, ParseError>;

impl Parser<'_> {
    fn err<T>(&self, pos: Pos, message: impl Into<String>) -> PResult<T> {
        Err(ParseError {
            origin: self.origin.to_string(),
            line: pos.line,
            column: pos.column,
            message: message.into(),
        })
    }

    fn peek(&self) -> Option<&(Tok, Pos)> {
        self.toks.get(self.i)
    }

    fn next_pos(&self) -> Pos {
        self.peek().map(|t| t.1).unwrap_or(self.end)
    }

    fn expect(&mut self, want: Tok, what: &str) -> PResult<Pos> {
        match self.peek() {
            Some((t, p)) if *t == want => {
                let p = *p;
                self.i += 1;
                Ok(p)
            }
            Some((t, p)) => self.err(*p, format!("expected {what}, found {}", t.describe())),
            None => self.err(self.end, format!("expected {what}, found end of input")),
        }
    }

    fn statements(&mut self) -> PResult<Vec<Statement>> {
        let mut out = Vec::new();
        while let Some((tok, pos)) = self.peek().cloned() {
            match tok {
                Tok::Const => {
                    self.i += 1;
                    let name_pos = self.next_pos();
                    let name = match self.peek() {
                        Some((Tok::Ident(n), _)) => n.clone(),
                        _ => return self.err(name_pos, "expected a constant name after `#const`"),
                    };
                    self.i += 1;
                    self.expect(Tok::Eq, "`=`")?;
                    let vpos = self.next_pos();
                    let value = match self.peek() {
                        Some((Tok::Int(v), _)) => *v,
                        _ => return self.err(vpos, "expected an integer value for the constant"),
                    };
                    self.i += 1;
                    self.expect(Tok::Dot, "`.` ending the `#const` directive")?;
                    out.push(Statement::Const(name, value, name_pos));
                }
                Tok::If => {
                    self.i += 1;
                    let npos = self.next_pos();
                    match self.peek() {
                        Some((Tok::Ident(n), _)) if n == "not" => self.i += 1,
                        _ => {
                            return self.err(
                                npos,
                                "expected `not hasAngle(J,A,timemax)`: the only integrity \
                                 constraint allowed in a KB is a goal",
                            )
                        }
                    }
                    let atom = self.atom()?;
                    self.expect(Tok::Dot, "`.` ending the goal constraint")?;
                    out.push(Statement::GoalConstraint(atom));
                }
                Tok::Ident(_) => {
                    let atom = self.atom()?;
                    match self.peek() {
                        Some((Tok::Dot, _)) => self.i += 1,
                        Some((Tok::If, p)) => {
                            return self.err(
                                *p,
                                "rules are not allowed in a knowledge base: expected `.` ending a fact",
                            )
                        }
                        Some((t, p)) => {
                            return self.err(*p, format!("expected `.` ending the fact, found {}", t.describe()))
                        }
                        None => return self.err(self.end, "expected `.` ending the fact, found end of input"),
                    }
                    out.push(Statement::Fact(atom));
                }
                other => {
                    return self.err(
                        pos,
                        format!(
                            "expected a fact, `#const` or a goal constraint, found {}",
                            other.describe()
                        ),
                    )
                }
            }
        }
        Ok(out)
    }

    fn atom(&mut self) -> PResult<Atom> {
        let pos = self.next_pos();
        let name = match self.peek() {
            Some((Tok::Ident(n), _)) => n.clone(),
            Some((t, p)) => return self.err(*p, format!("expected a predicate name, found {}", t.describe())),
            None => return self.err(self.end, "expected a predicate name, found end of input"),
        };
        self.i += 1;
        let mut args = Vec::new();
        if matches!(self.peek(), Some((Tok::LParen, _))) {
            self.i += 1;
            loop {
                let tpos = self.next_pos();
                let term = self.term()?;
                args.push((term, tpos));
                match self.peek() {
                    Some((Tok::Comma, _)) => self.i += 1,
                    Some((Tok::RParen, _)) => {
                        self.i += 1;
                        break;
                    }
                    Some((t, p)) => {
                        return self.err(
                            *p,
                            format!(
                                "expected `,` or `)` in the arguments of `{name}`, found {}",
                                t.describe()
                            ),
                        )
                    }
                    None => return self.err(self.end, format!("unclosed `(` in `{name}`")),
                }
            }
        }
        Ok(Atom { name, args, pos })
    }

    fn simple_term(&mut self) -> PResult<Term> {
        match self.peek().cloned() {
            Some((Tok::Int(v), _)) => {
                self.i += 1;
                Ok(Term::Int(v))
            }
            Some((Tok::Decimal(d), p)) => {
                self.i += 1;
                Ok(Term::Decimal(d, p))
            }
            Some((Tok::Ident(n), p)) => {
                self.i += 1;
                Ok(Term::Const(n, p))
            }
            Some((Tok::Variable(v), p)) => self.err(
                p,
                format!("variable `{v}` in a fact: a knowledge base holds ground facts only"),
            ),
            Some((t, p)) => self.err(p, format!("expected a number or a constant, found {}", t.describe())),
            None => self.err(self.end, "expected a number or a constant, found end of input"),
        }
    }

    fn term(&mut self) -> PResult<Term> {
        let first = self.simple_term()?;
        if matches!(self.peek(), Some((Tok::DotDot, _))) {
            self.i += 1;
            let second = self.simple_term()?;
            return Ok(Term::Range(Box::new(first), Box::new(second)));
        }
        Ok(first)
    }
}

/// Values of a term once constants are known.
enum Value {
    Int(i64),
    Range(i64, TimeBound),
}

struct Evaluator<'a> {
    origin: &'a str,
    consts: HashMap<String, i64>,
    /// Values produced by range expansion so far (bounded by [`MAX_EXPANDED`]).
    expanded: std::cell::Cell<u64>,
}

impl Evaluator<'_> {
    fn err<T>(&self, pos: Pos, message: impl Into<String>) -> PResult<T> {
        Err(ParseError {
            origin: self.origin.to_string(),
            line: pos.line,
            column: pos.column,
            message: message.into(),
        })
    }

    fn int(&self, term: &Term, pos: Pos) -> PResult<i64> {
        match term {
            Term::Int(v) => Ok(*v),
            Term::Const(name, p) => match self.consts.get(name) {
                Some(v) => Ok(*v),
                None => self.err(
                    *p,
                    format!("undefined constant `{name}`: expected a number or a constant defined with `#const`"),
                ),
            },
            Term::Range(..) => self.err(pos, "expected a single value, found a range"),
            Term::Decimal(d, p) => self.err(
                *p,
                format!(
                    "decimal number `{d}`: only the angle of `hasAngle(J,A,0)` may have decimals \
                     (an off-grid start); everything else is an integer"
                ),
            ),
        }
    }

    /// A value allowing ranges; `timemax` stays symbolic as a range bound.
    fn value(&self, term: &Term, pos: Pos) -> PResult<Value> {
        match term {
            Term::Range(a, b) => {
                let from = self.int(a, pos)?;
                let to = match &**b {
                    Term::Const(name, _) if name == "timemax" => TimeBound::Timemax,
                    other => TimeBound::At(self.int(other, pos)?),
                };
                Ok(Value::Range(from, to))
            }
            other => Ok(Value::Int(self.int(other, pos)?)),
        }
    }

    fn arity(&self, atom: &Atom, want: usize, shape: &str) -> PResult<()> {
        if atom.args.len() != want {
            return self.err(
                atom.pos,
                format!(
                    "`{}` takes {want} argument(s) (`{shape}`), found {}",
                    atom.name,
                    atom.args.len()
                ),
            );
        }
        Ok(())
    }

    /// Expands a unary fact that may be a finite range (`joint(1..5)`).
    fn ints(&self, atom: &Atom) -> PResult<Vec<i64>> {
        let (term, pos) = &atom.args[0];
        match self.value(term, *pos)? {
            Value::Int(v) => Ok(vec![v]),
            Value::Range(from, TimeBound::At(to)) => {
                if to.saturating_sub(from) > MAX_RANGE {
                    return self.err(*pos, format!("range {from}..{to} is larger than {MAX_RANGE} values"));
                }
                let total = self.expanded.get() + (to.saturating_sub(from) + 1).max(0) as u64;
                if total > MAX_EXPANDED {
                    return self.err(
                        *pos,
                        format!("the ranges of this file expand to more than {MAX_EXPANDED} values"),
                    );
                }
                self.expanded.set(total);
                Ok((from..=to).collect())
            }
            Value::Range(_, TimeBound::Timemax) => self.err(
                *pos,
                format!("`{}` cannot range up to `timemax`: only `time/1` can", atom.name),
            ),
        }
    }

    fn fact(&self, atom: &Atom, kb: &mut KnowledgeBase) -> PResult<()> {
        match atom.name.as_str() {
            "joint" => {
                self.arity(atom, 1, "joint(J)")?;
                kb.joints.extend(self.ints(atom)?);
            }
            "angle" | "angles" => {
                self.arity(atom, 1, "angle(A)")?;
                kb.angles.extend(self.ints(atom)?);
            }
            "isLinked" => {
                self.arity(atom, 2, "isLinked(J1,J2)")?;
                let a = self.int(&atom.args[0].0, atom.args[0].1)?;
                let b = self.int(&atom.args[1].0, atom.args[1].1)?;
                kb.links.insert((a, b));
            }
            "time" => {
                self.arity(atom, 1, "time(T)")?;
                let (term, pos) = &atom.args[0];
                let range = match self.value(term, *pos)? {
                    Value::Int(v) => TimeRange {
                        from: v,
                        to: TimeBound::At(v),
                    },
                    Value::Range(from, to) => TimeRange { from, to },
                };
                kb.times.insert(range);
            }
            "hasAngle" => {
                self.arity(atom, 3, "hasAngle(J,A,T)")?;
                let j = self.int(&atom.args[0].0, atom.args[0].1)?;
                let t = self.int(&atom.args[2].0, atom.args[2].1)?;
                if let (Term::Decimal(d, p), _) = &atom.args[1] {
                    // An off-grid start: the angle exactly (docs/geometry.md).
                    if t != 0 {
                        return self.err(
                            *p,
                            format!(
                                "hasAngle({j},{d},{t}): an angle with decimals is an off-grid start, at time 0 only"
                            ),
                        );
                    }
                    let a = crate::angle::Deg::parse(d).map_err(|m| ParseError {
                        origin: self.origin.to_string(),
                        line: p.line,
                        column: p.column,
                        message: m,
                    })?;
                    kb.off_grid.insert((j, a));
                } else {
                    let a = self.int(&atom.args[1].0, atom.args[1].1)?;
                    kb.has_angle.insert((j, a, t));
                }
            }
            "goal" => {
                self.arity(atom, 2, "goal(J,A)")?;
                let j = self.int(&atom.args[0].0, atom.args[0].1)?;
                let a = self.int(&atom.args[1].0, atom.args[1].1)?;
                kb.goals.insert((j, a));
            }
            other => {
                return self.err(
                    atom.pos,
                    format!(
                        "unknown predicate `{other}/{}`: expected one of joint/1, angle/1, angles/1, \
                         isLinked/2, time/1, hasAngle/3, goal/2",
                        atom.args.len()
                    ),
                )
            }
        }
        Ok(())
    }

    fn goal_constraint(&self, atom: &Atom, kb: &mut KnowledgeBase) -> PResult<()> {
        if atom.name != "hasAngle" || atom.args.len() != 3 {
            return self.err(
                atom.pos,
                format!(
                    "expected `hasAngle(J,A,timemax)` in a goal constraint, found `{}/{}`",
                    atom.name,
                    atom.args.len()
                ),
            );
        }
        let (last, lpos) = &atom.args[2];
        if !matches!(last, Term::Const(n, _) if n == "timemax") {
            return self.err(*lpos, "a goal constraint must refer to time `timemax`");
        }
        let j = self.int(&atom.args[0].0, atom.args[0].1)?;
        let a = self.int(&atom.args[1].0, atom.args[1].1)?;
        kb.goals.insert((j, a));
        Ok(())
    }
}

/// Parses a KB in ASP fact form. `origin` (usually the file name) prefixes errors.
pub fn parse_kb(origin: &str, text: &str) -> Result<KnowledgeBase, ParseError> {
    let lexer = Lexer::new(text);
    let end = {
        let mut l = Lexer::new(text);
        while l.bump().is_some() {}
        l.pos()
    };
    let toks = lexer.tokens().map_err(|(pos, message)| ParseError {
        origin: origin.to_string(),
        line: pos.line,
        column: pos.column,
        message,
    })?;
    let mut parser = Parser {
        toks,
        i: 0,
        origin,
        end,
    };
    let statements = parser.statements()?;

    let mut eval = Evaluator {
        origin,
        consts: HashMap::new(),
        expanded: std::cell::Cell::new(0),
    };
    let mut kb = KnowledgeBase::default();
    for st in &statements {
        if let Statement::Const(name, value, pos) = st {
            match name.as_str() {
                "granularity" | "timemax" => {}
                other => {
                    return eval.err(
                        *pos,
                        format!("unknown constant `{other}`: expected `granularity` or `timemax`"),
                    )
                }
            }
            if eval.consts.insert(name.clone(), *value).is_some() {
                return eval.err(*pos, format!("constant `{name}` is defined twice"));
            }
        }
    }
    kb.granularity = eval.consts.get("granularity").copied();
    kb.timemax = eval.consts.get("timemax").copied();
    for st in &statements {
        match st {
            Statement::Fact(atom) => eval.fact(atom, &mut kb)?,
            Statement::GoalConstraint(atom) => eval.goal_constraint(atom, &mut kb)?,
            Statement::Const(..) => {}
        }
    }
    Ok(kb)
}

/// Why a KB could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// The reason is part of the message and not a `source`, so that error
    /// chains (`anyhow`'s `{:#}`) do not print it twice.
    #[error("{path}: cannot read: {reason}")]
    Io { path: String, reason: std::io::Error },
    #[error(transparent)]
    Parse(#[from] ParseError),
    #[error("{path}: {message}")]
    Serde { path: String, message: String },
}

impl KnowledgeBase {
    /// Reads a KB from a file: `.json` and `.toml` by their serde form, anything
    /// else as ASP facts (paper or CAP variant, told apart per atom).
    pub fn load(path: &Path) -> Result<Self, LoadError> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|reason| LoadError::Io {
            path: name.clone(),
            reason,
        })?;
        match path.extension().and_then(|e| e.to_str()) {
            Some("json") => serde_json::from_str(&text).map_err(|e| LoadError::Serde {
                path: name,
                message: e.to_string(),
            }),
            Some("toml") => toml::from_str(&text).map_err(|e| LoadError::Serde {
                path: name,
                message: e.to_string(),
            }),
            _ => Ok(parse_kb(&name, &text)?),
        }
    }

    /// Parses ASP facts; `origin` names the source in error messages.
    pub fn from_asp(origin: &str, text: &str) -> Result<Self, ParseError> {
        parse_kb(origin, text)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(text: &str) -> ParseError {
        parse_kb("t.lp", text).expect_err("should not parse")
    }

    #[test]
    fn several_facts_per_line_ranges_and_comments() {
        let kb = parse_kb(
            "t.lp",
            "joint(1..3). angle(0). angle(180). % a comment\n%* block\n comment *% isLinked(1,2).\n\
             time(0..timemax). hasAngle(1,0,0). goal(2,180). #const granularity = 180 .",
        )
        .unwrap();
        assert_eq!(kb.joints.iter().copied().collect::<Vec<_>>(), vec![1, 2, 3]);
        assert_eq!(kb.angles.len(), 2);
        assert_eq!(kb.granularity, Some(180));
        assert!(kb.has_time(0));
        assert!(kb.goals.contains(&(2, 180)));
    }

    #[test]
    fn cap_goal_constraints_become_goals() {
        let kb = parse_kb("t.lp", "angles(0). #const timemax = 1 . :- not hasAngle(3,90,timemax).").unwrap();
        assert!(kb.goals.contains(&(3, 90)));
        assert_eq!(kb.timemax, Some(1));
    }

    #[test]
    fn errors_are_located() {
        let e = err("joint(1).\n  foo(2).");
        assert_eq!((e.line, e.column), (2, 3));
        assert!(e.message.contains("unknown predicate `foo/1`"), "{e}");
        assert_eq!(e.to_string().split(':').next(), Some("t.lp"));
    }

    #[test]
    fn rejects_what_a_fact_file_cannot_hold() {
        assert!(err("joint(J).").message.contains("variable `J`"));
        assert!(err("a :- b.").message.contains("unknown predicate") || err("a :- b.").message.contains("rules"));
        assert!(err("joint(1) :- angle(0).").message.contains("rules are not allowed"));
        assert!(err("joint(1)").message.contains("end of input"));
        assert!(err("hasAngle(1,2).").message.contains("takes 3 argument"));
        assert!(err("#show a/1.").message.contains("#show"));
        assert!(err("#const foo = 3.").message.contains("unknown constant"));
        assert!(err("hasAngle(1,0,timemax).")
            .message
            .contains("undefined constant `timemax`"));
        assert!(err(":- not hasAngle(1,0,3).").message.contains("timemax"));
        assert!(err(":- hasAngle(1,0,timemax).").message.contains("not hasAngle"));
        assert!(err("joint(1..timemax).").message.contains("only `time/1`"));
        assert!(err("joint(99999999999999999999).").message.contains("out of range"));
        assert!(err("%* open").message.contains("unterminated"));
        assert!(err("#const granularity = 90. #const granularity = 45.")
            .message
            .contains("twice"));
    }
}
