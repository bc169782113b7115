//! The expressions of `--keep`, `--by` and `--pareto`: arithmetic (`+ - * /`, unary `-`),
//! comparisons (`< <= > >= == !=`), logic (`&& || !`), the functions `abs sqrt min max`,
//! numbers, parentheses and the names of a row's columns. Parsed and type-checked once into a
//! postfix program ([`Expr`]), which [`Expr::eval`] runs on each row with no allocation.

use crate::core::real::Real;
use std::fmt;

/// A value's type: a number, or a truth value (comparisons and logic).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Type {
    Number,
    Bool,
}

impl fmt::Display for Type {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Type::Number => "a number",
            Type::Bool => "a truth value",
        })
    }
}

/// Why an expression does not compile: its text, and what is wrong where.
#[derive(Clone, Debug, PartialEq)]
pub struct Error {
    pub text: String,
    pub kind: ErrorKind,
}

/// Where in an expression: a token and its column (from 1), or the end.
#[derive(Clone, Debug, PartialEq)]
pub enum Place {
    Token { token: String, column: usize },
    End,
}

/// What is wrong in an expression (columns count from 1).
#[derive(Clone, Debug, PartialEq)]
pub enum ErrorKind {
    /// Digits that do not read as a number (`1.2.3`).
    BadNumber { token: String, column: usize },
    /// A single `=`.
    Assignment { column: usize },
    /// A character no token starts with.
    BadCharacter { character: char, column: usize },
    /// A name that is neither a column nor a function; `allowed` are the column names.
    UnknownName {
        name: String,
        column: usize,
        allowed: Vec<String>,
    },
    /// An operator's or function's operand of the wrong type.
    Operand {
        operator: String,
        column: usize,
        want: Type,
        got: Type,
    },
    /// The whole expression is of the wrong type.
    Result { got: Type, want: Type },
    /// A function given the wrong number of arguments.
    Arguments {
        function: String,
        column: usize,
        want: usize,
        got: usize,
    },
    /// A `(` or `)` missing.
    Expected { symbol: &'static str, found: Place },
    /// A second comparison after a first (`1 < a < 3`).
    Chained { at: Place },
    /// A symbol where a value was expected.
    Misplaced { symbol: &'static str, column: usize },
    /// The end where a value was expected.
    EarlyEnd,
    /// More after a complete expression.
    Trailing { at: Place },
    /// Parentheses, function calls or unary operators nested deeper than [`MAX_NESTING`].
    TooDeep { column: usize },
}

/// The deepest nesting of parentheses, function calls and unary operators an expression may
/// have: the parser recurses once per level, so this bounds its stack.
pub const MAX_NESTING: usize = 256;

impl fmt::Display for Place {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Place::Token { token, column } => write!(f, "`{token}` at column {column}"),
            Place::End => f.write_str("the end"),
        }
    }
}

impl fmt::Display for ErrorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ErrorKind::BadNumber { token, column } => {
                write!(f, "`{token}` at column {column} is not a number")
            }
            ErrorKind::Assignment { column } => {
                write!(f, "`=` at column {column}: write `==` to compare")
            }
            ErrorKind::BadCharacter { character, column } => write!(
                f,
                "`{character}` at column {column} is not part of an expression (allowed: numbers, column names, + - * / < <= > >= == != && || ! ( ) , and {})",
                FUNCTIONS.join(" ")
            ),
            ErrorKind::UnknownName {
                name,
                column,
                allowed,
            } => write!(
                f,
                "unknown name `{name}` at column {column}; allowed are {} (and the functions {})",
                allowed.join(", "),
                FUNCTIONS.join(", ")
            ),
            ErrorKind::Operand {
                operator,
                column,
                want,
                got,
            } => write!(
                f,
                "`{operator}` at column {column} needs {want}, but its operand is {got}"
            ),
            ErrorKind::Result { got, want } => write!(
                f,
                "is {got}, but {want} is needed here{}",
                if *want == Type::Bool {
                    " (a condition such as `lift_mean > 1e-5`)"
                } else {
                    " (a quantity such as `lift_mean / power_mean`)"
                }
            ),
            ErrorKind::Arguments {
                function,
                column,
                want,
                got,
            } => write!(
                f,
                "`{function}` at column {column} takes {want} argument{}, not {got}",
                if *want == 1 { "" } else { "s" }
            ),
            ErrorKind::Expected { symbol, found } => {
                write!(f, "expected `{symbol}` but found {found}")
            }
            ErrorKind::Chained { at } => {
                write!(f, "{at}: comparisons do not chain; join them with `&&`")
            }
            ErrorKind::Misplaced { symbol, column } => {
                write!(f, "`{symbol}` at column {column} where a value was expected")
            }
            ErrorKind::EarlyEnd => f.write_str("the expression ends where a value was expected"),
            ErrorKind::Trailing { at } => write!(f, "unexpected {at} after a complete expression"),
            ErrorKind::TooDeep { column } => write!(
                f,
                "nested deeper than {MAX_NESTING} levels (parentheses, calls and unary operators) at column {column}"
            ),
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // "TEXT" is a number, …: the type of the whole; "TEXT": … for the rest.
        match &self.kind {
            ErrorKind::Result { .. } => write!(f, "\"{}\" {}", self.text, self.kind),
            kind => write!(f, "\"{}\": {kind}", self.text),
        }
    }
}

impl std::error::Error for Error {}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Op {
    Const(f64),
    /// A column of the row.
    Var(usize),
    Neg,
    Not,
    Add,
    Sub,
    Mul,
    Div,
    Lt,
    Le,
    Gt,
    Ge,
    Eq,
    Ne,
    And,
    Or,
    Abs,
    Sqrt,
    Min,
    Max,
}

/// A compiled expression: a postfix program over a row's columns.
#[derive(Clone, Debug)]
pub struct Expr {
    /// The text as given.
    pub text: String,
    pub ty: Type,
    ops: Vec<Op>,
    depth: usize,
}

const FUNCTIONS: [&str; 4] = ["abs", "sqrt", "min", "max"];

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Num(f64),
    Name(String),
    Sym(&'static str),
}

struct Parser<'a> {
    text: &'a str,
    toks: Vec<(Tok, usize)>,
    pos: usize,
    names: &'a [String],
    ops: Vec<Op>,
    /// The current nesting (parentheses, calls, unary operators), at most [`MAX_NESTING`].
    nesting: usize,
}

const SYMBOLS: [&str; 17] = [
    "&&", "||", "<=", ">=", "==", "!=", "<", ">", "!", "+", "-", "*", "/", "(", ")", ",", "=",
];

fn lex(text: &str) -> Result<Vec<(Tok, usize)>, ErrorKind> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        if c.is_ascii_whitespace() {
            i += 1;
        } else if c.is_ascii_digit() || (c == b'.' && b.get(i + 1).is_some_and(u8::is_ascii_digit))
        {
            let s = i;
            while i < b.len() && (b[i].is_ascii_digit() || b[i] == b'.') {
                i += 1;
            }
            if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
                let mut j = i + 1;
                if j < b.len() && (b[j] == b'+' || b[j] == b'-') {
                    j += 1;
                }
                if j < b.len() && b[j].is_ascii_digit() {
                    i = j;
                    while i < b.len() && b[i].is_ascii_digit() {
                        i += 1;
                    }
                }
            }
            let v: f64 = text[s..i].parse().map_err(|_| ErrorKind::BadNumber {
                token: text[s..i].to_string(),
                column: s + 1,
            })?;
            out.push((Tok::Num(v), s));
        } else if c.is_ascii_alphabetic() || c == b'_' {
            let s = i;
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
                i += 1;
            }
            out.push((Tok::Name(text[s..i].to_string()), s));
        } else if let Some(sym) = SYMBOLS.iter().find(|s| text[i..].starts_with(**s)) {
            if *sym == "=" {
                return Err(ErrorKind::Assignment { column: i + 1 });
            }
            out.push((Tok::Sym(sym), i));
            i += sym.len();
        } else {
            return Err(ErrorKind::BadCharacter {
                character: text[i..].chars().next().unwrap(),
                column: i + 1,
            });
        }
    }
    Ok(out)
}

impl Parser<'_> {
    fn peek(&self) -> Option<&Tok> {
        self.toks.get(self.pos).map(|t| &t.0)
    }
    fn at(&self) -> Place {
        match self.toks.get(self.pos) {
            Some((t, c)) => Place::Token {
                token: show(t),
                column: c + 1,
            },
            None => Place::End,
        }
    }
    fn eat(&mut self, sym: &str) -> bool {
        if self.peek() == Some(&Tok::Sym(leak(sym))) {
            self.pos += 1;
            true
        } else {
            false
        }
    }
    fn expect(&mut self, symbol: &'static str) -> Result<(), ErrorKind> {
        if self.eat(symbol) {
            Ok(())
        } else {
            Err(ErrorKind::Expected {
                symbol,
                found: self.at(),
            })
        }
    }
    fn need(&self, got: Type, want: Type, what: &str, col: usize) -> Result<(), ErrorKind> {
        if got == want {
            Ok(())
        } else {
            Err(ErrorKind::Operand {
                operator: what.to_string(),
                column: col + 1,
                want,
                got,
            })
        }
    }
    fn col(&self) -> usize {
        self.toks.get(self.pos).map_or(self.text.len(), |t| t.1)
    }

    fn or(&mut self) -> Result<Type, ErrorKind> {
        let mut t = self.and()?;
        while self.peek() == Some(&Tok::Sym("||")) {
            let c = self.col();
            self.pos += 1;
            self.need(t, Type::Bool, "||", c)?;
            let r = self.and()?;
            self.need(r, Type::Bool, "||", c)?;
            self.ops.push(Op::Or);
            t = Type::Bool;
        }
        Ok(t)
    }
    fn and(&mut self) -> Result<Type, ErrorKind> {
        let mut t = self.cmp()?;
        while self.peek() == Some(&Tok::Sym("&&")) {
            let c = self.col();
            self.pos += 1;
            self.need(t, Type::Bool, "&&", c)?;
            let r = self.cmp()?;
            self.need(r, Type::Bool, "&&", c)?;
            self.ops.push(Op::And);
            t = Type::Bool;
        }
        Ok(t)
    }
    fn cmp(&mut self) -> Result<Type, ErrorKind> {
        let t = self.sum()?;
        let op = match self.peek() {
            Some(Tok::Sym("<")) => Op::Lt,
            Some(Tok::Sym("<=")) => Op::Le,
            Some(Tok::Sym(">")) => Op::Gt,
            Some(Tok::Sym(">=")) => Op::Ge,
            Some(Tok::Sym("==")) => Op::Eq,
            Some(Tok::Sym("!=")) => Op::Ne,
            _ => return Ok(t),
        };
        let c = self.col();
        let sym = show(self.peek().unwrap());
        self.pos += 1;
        self.need(t, Type::Number, &sym, c)?;
        let r = self.sum()?;
        self.need(r, Type::Number, &sym, c)?;
        self.ops.push(op);
        if matches!(
            self.peek(),
            Some(Tok::Sym("<" | "<=" | ">" | ">=" | "==" | "!="))
        ) {
            return Err(ErrorKind::Chained { at: self.at() });
        }
        Ok(Type::Bool)
    }
    fn sum(&mut self) -> Result<Type, ErrorKind> {
        let mut t = self.product()?;
        loop {
            let op = match self.peek() {
                Some(Tok::Sym("+")) => Op::Add,
                Some(Tok::Sym("-")) => Op::Sub,
                _ => return Ok(t),
            };
            let c = self.col();
            let sym = show(self.peek().unwrap());
            self.pos += 1;
            self.need(t, Type::Number, &sym, c)?;
            let r = self.product()?;
            self.need(r, Type::Number, &sym, c)?;
            self.ops.push(op);
            t = Type::Number;
        }
    }
    fn product(&mut self) -> Result<Type, ErrorKind> {
        let mut t = self.unary()?;
        loop {
            let op = match self.peek() {
                Some(Tok::Sym("*")) => Op::Mul,
                Some(Tok::Sym("/")) => Op::Div,
                _ => return Ok(t),
            };
            let c = self.col();
            let sym = show(self.peek().unwrap());
            self.pos += 1;
            self.need(t, Type::Number, &sym, c)?;
            let r = self.unary()?;
            self.need(r, Type::Number, &sym, c)?;
            self.ops.push(op);
            t = Type::Number;
        }
    }
    /// One level deeper (a `(`, a call or a unary operator at column `c`), or
    /// [`ErrorKind::TooDeep`].
    fn deeper(&mut self, c: usize) -> Result<(), ErrorKind> {
        self.nesting += 1;
        if self.nesting > MAX_NESTING {
            return Err(ErrorKind::TooDeep { column: c + 1 });
        }
        Ok(())
    }
    fn unary(&mut self) -> Result<Type, ErrorKind> {
        let c = self.col();
        self.deeper(c)?;
        let t = self.unary_inner(c);
        self.nesting -= 1;
        t
    }
    fn unary_inner(&mut self, c: usize) -> Result<Type, ErrorKind> {
        if self.eat("-") {
            let t = self.unary()?;
            self.need(t, Type::Number, "-", c)?;
            self.ops.push(Op::Neg);
            return Ok(Type::Number);
        }
        if self.eat("!") {
            let t = self.unary()?;
            self.need(t, Type::Bool, "!", c)?;
            self.ops.push(Op::Not);
            return Ok(Type::Bool);
        }
        self.primary()
    }
    fn primary(&mut self) -> Result<Type, ErrorKind> {
        let Some((tok, c)) = self.toks.get(self.pos).cloned() else {
            return Err(ErrorKind::EarlyEnd);
        };
        self.pos += 1;
        match tok {
            Tok::Num(v) => {
                self.ops.push(Op::Const(v));
                Ok(Type::Number)
            }
            Tok::Sym("(") => {
                let t = self.or()?;
                self.expect(")")?;
                Ok(t)
            }
            Tok::Name(n) if FUNCTIONS.contains(&n.as_str()) => {
                self.expect("(")?;
                let mut args = 0;
                loop {
                    let ac = self.col();
                    let t = self.or()?;
                    self.need(t, Type::Number, &n, ac)?;
                    args += 1;
                    if !self.eat(",") {
                        break;
                    }
                }
                self.expect(")")?;
                let (want, op) = match n.as_str() {
                    "abs" => (1, Op::Abs),
                    "sqrt" => (1, Op::Sqrt),
                    "min" => (2, Op::Min),
                    _ => (2, Op::Max),
                };
                if args != want {
                    return Err(ErrorKind::Arguments {
                        function: n,
                        column: c + 1,
                        want,
                        got: args,
                    });
                }
                self.ops.push(op);
                Ok(Type::Number)
            }
            Tok::Name(n) => match self.names.iter().position(|x| *x == n) {
                Some(i) => {
                    self.ops.push(Op::Var(i));
                    Ok(Type::Number)
                }
                None => Err(ErrorKind::UnknownName {
                    name: n,
                    column: c + 1,
                    allowed: self.names.to_vec(),
                }),
            },
            Tok::Sym(symbol) => Err(ErrorKind::Misplaced {
                symbol,
                column: c + 1,
            }),
        }
    }
}

fn show(t: &Tok) -> String {
    match t {
        Tok::Num(v) => v.to_string(),
        Tok::Name(n) => n.clone(),
        Tok::Sym(s) => s.to_string(),
    }
}

/// The `&'static` spelling of a symbol (symbols are compared as `Tok::Sym`).
fn leak(sym: &str) -> &'static str {
    SYMBOLS.iter().find(|s| **s == sym).copied().unwrap_or("")
}

impl Expr {
    /// Compiles `text` over the columns `names` (a row gives their values in this order). The
    /// result must have type `want`. Errors name the token, its column and the allowed names.
    pub fn compile(text: &str, names: &[String], want: Type) -> Result<Expr, Error> {
        let error = |kind| Error {
            text: text.to_string(),
            kind,
        };
        let toks = lex(text).map_err(error)?;
        let mut p = Parser {
            text,
            toks,
            pos: 0,
            names,
            ops: Vec::new(),
            nesting: 0,
        };
        let ty = p.or().map_err(error)?;
        if p.pos < p.toks.len() {
            return Err(error(ErrorKind::Trailing { at: p.at() }));
        }
        if ty != want {
            return Err(error(ErrorKind::Result { got: ty, want }));
        }
        // The stack depth the program needs, so that evaluation never grows it.
        let (mut d, mut depth) = (0usize, 0usize);
        for op in &p.ops {
            match op {
                Op::Const(_) | Op::Var(_) => d += 1,
                Op::Neg | Op::Not | Op::Abs | Op::Sqrt => {}
                _ => d -= 1,
            }
            depth = depth.max(d);
        }
        Ok(Expr {
            text: text.to_string(),
            ty,
            ops: p.ops,
            depth,
        })
    }

    /// The value on a row (truth values as 1 and 0). Comparisons with NaN are false.
    pub fn eval(&self, row: &[f64]) -> f64 {
        self.eval_as(row)
    }

    /// [`Expr::eval`] in any [`Real`]: `trim` runs it on dual numbers, so that an expression's
    /// gradient follows its columns' (comparisons look at the values; `abs`, `min` and `max`
    /// take the derivative of the branch taken).
    pub fn eval_as<T: Real>(&self, row: &[T]) -> T {
        let mut stack = [T::zero(); 64];
        let mut heap;
        let s: &mut [T] = if self.depth <= stack.len() {
            &mut stack
        } else {
            heap = vec![T::zero(); self.depth];
            &mut heap
        };
        let mut n = 0;
        let b = |x: bool| if x { T::one() } else { T::zero() };
        let zero = T::zero();
        for op in &self.ops {
            match *op {
                Op::Const(v) => {
                    s[n] = T::k(v);
                    n += 1;
                }
                Op::Var(i) => {
                    s[n] = row[i];
                    n += 1;
                }
                Op::Neg => s[n - 1] = -s[n - 1],
                Op::Not => s[n - 1] = b(s[n - 1] == zero),
                Op::Abs => s[n - 1] = s[n - 1].abs(),
                Op::Sqrt => s[n - 1] = s[n - 1].sqrt(),
                op => {
                    let (x, y) = (s[n - 2], s[n - 1]);
                    n -= 1;
                    s[n - 1] = match op {
                        Op::Add => x + y,
                        Op::Sub => x - y,
                        Op::Mul => x * y,
                        Op::Div => x / y,
                        Op::Lt => b(x < y),
                        Op::Le => b(x <= y),
                        Op::Gt => b(x > y),
                        Op::Ge => b(x >= y),
                        Op::Eq => b(x == y),
                        Op::Ne => b(x != y),
                        Op::And => b(x != zero && y != zero),
                        Op::Or => b(x != zero || y != zero),
                        // NaN propagates (f64::min would drop it).
                        Op::Min => {
                            if x.is_nan() || y.is_nan() {
                                T::nan()
                            } else {
                                x.min(y)
                            }
                        }
                        Op::Max => {
                            if x.is_nan() || y.is_nan() {
                                T::nan()
                            } else {
                                x.max(y)
                            }
                        }
                        _ => unreachable!(),
                    };
                }
            }
        }
        s[0]
    }

    /// The columns the expression reads (indices into the names it was compiled over).
    pub fn variables(&self) -> impl Iterator<Item = usize> + '_ {
        self.ops.iter().filter_map(|op| match op {
            Op::Var(i) => Some(*i),
            _ => None,
        })
    }

    /// True where a condition holds (a NaN result is false).
    pub fn holds(&self, row: &[f64]) -> bool {
        self.eval(row) == 1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names() -> Vec<String> {
        ["index", "a", "b", "lift_mean"]
            .iter()
            .map(|s| s.to_string())
            .collect()
    }

    fn num(text: &str, row: &[f64]) -> f64 {
        Expr::compile(text, &names(), Type::Number)
            .unwrap()
            .eval(row)
    }

    #[test]
    fn precedence_and_functions() {
        let r = [7.0, 2.0, -3.0, 1.5e-5];
        assert_eq!(num("1 + 2 * 3", &r), 7.0);
        assert_eq!(num("(1 + 2) * 3", &r), 9.0);
        assert_eq!(num("a - b - 1", &r), 4.0);
        assert_eq!(num("8 / a / 2", &r), 2.0);
        assert_eq!(num("-a * b", &r), 6.0);
        assert_eq!(num("abs(b) + sqrt(4) + min(a, b) + max(a, b)", &r), 4.0);
        assert_eq!(num("lift_mean * 1e5", &r), 1.5e-5 * 1e5);
        assert_eq!(num(".5e1 + index", &r), 12.0);
    }

    #[test]
    fn logic() {
        let names = names();
        let c = |t: &str| Expr::compile(t, &names, Type::Bool).unwrap();
        let r = [0.0, 2.0, -3.0, 1.5e-5];
        assert!(c("a > 1 && b < 0").holds(&r));
        assert!(!c("a > 1 && !(b < 0)").holds(&r));
        assert!(c("a > 5 || b <= -3").holds(&r));
        assert!(c("!(a == 2) || b != 0").holds(&r));
        assert!(c("a >= 2 && a <= 2 && lift_mean > 2e-5 || a == 2").holds(&r));
        // NaN compares false either way, and sqrt of a negative is NaN.
        assert!(!c("sqrt(b) > 0").holds(&r));
        assert!(!c("sqrt(b) <= 0").holds(&r));
        assert!(!c("max(sqrt(b), 1) > 0").holds(&r));
    }

    #[test]
    fn errors_name_the_token() {
        let names = names();
        let e = Expr::compile("lift_man > 1", &names, Type::Bool)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("unknown name `lift_man` at column 1") && e.contains("lift_mean"),
            "{e}"
        );
        let e = Expr::compile("a + (b > 1)", &names, Type::Bool)
            .unwrap_err()
            .to_string();
        assert!(e.contains("`+` at column 3 needs a number"), "{e}");
        let e = Expr::compile("a && b", &names, Type::Bool)
            .unwrap_err()
            .to_string();
        assert!(e.contains("`&&` at column 3 needs a truth value"), "{e}");
        let e = Expr::compile("a + b", &names, Type::Bool)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("is a number, but a truth value is needed"),
            "{e}"
        );
        let e = Expr::compile("a > 1", &names, Type::Number)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("is a truth value, but a number is needed"),
            "{e}"
        );
        let e = Expr::compile("a = 1", &names, Type::Bool)
            .unwrap_err()
            .to_string();
        assert!(e.contains("write `==`"), "{e}");
        let e = Expr::compile("1 < a < 3", &names, Type::Bool)
            .unwrap_err()
            .to_string();
        assert!(e.contains("do not chain"), "{e}");
        let e = Expr::compile("min(a)", &names, Type::Number)
            .unwrap_err()
            .to_string();
        assert!(e.contains("takes 2 arguments, not 1"), "{e}");
        let e = Expr::compile("a $ b", &names, Type::Number)
            .unwrap_err()
            .to_string();
        assert!(e.contains("`$` at column 3"), "{e}");
        let e = Expr::compile("a b", &names, Type::Number)
            .unwrap_err()
            .to_string();
        assert!(e.contains("unexpected `b` at column 3"), "{e}");
        let e = Expr::compile("(a + 1", &names, Type::Number)
            .unwrap_err()
            .to_string();
        assert!(e.contains("expected `)` but found the end"), "{e}");
    }

    #[test]
    fn nesting_is_limited_at_parse_time() {
        let names = names();
        // At the limit it compiles (on a test thread's small stack) and runs.
        let ok = format!(
            "{}a{}",
            "(".repeat(MAX_NESTING - 1),
            ")".repeat(MAX_NESTING - 1)
        );
        let e = Expr::compile(&ok, &names, Type::Number).unwrap();
        assert_eq!(e.eval(&[0.0, 2.0, 0.0, 0.0]), 2.0);
        let unary = format!("{}a", "-".repeat(MAX_NESTING - 1));
        assert!(Expr::compile(&unary, &names, Type::Number).is_ok());
        // Past it (10,000 levels overflowed the stack before the limit): an error, no overflow.
        for text in [
            format!("{}a{}", "(".repeat(10_000), ")".repeat(10_000)),
            format!("{}a", "-".repeat(10_000)),
            format!("{}a > 1", "!".repeat(10_000)),
            format!("{}a{}", "abs(".repeat(10_000), ")".repeat(10_000)),
        ] {
            let e = Expr::compile(&text, &names, Type::Number).unwrap_err();
            let ErrorKind::TooDeep { column } = e.kind else {
                panic!("{}…: {e}", &text[..20]);
            };
            // The level past the limit: column 257 of `(((…` and `---…`, 1025 of `abs(abs(…`.
            let width = if text.starts_with("abs") { 4 } else { 1 };
            assert_eq!(column, MAX_NESTING * width + 1, "{}…", &text[..20]);
            assert!(e.to_string().contains("nested deeper than 256"), "{e}");
        }
    }

    #[test]
    fn deep_expressions_run_past_the_fixed_stack() {
        let names = names();
        let text = format!("{}a{}", "(1 + ".repeat(100), ")".repeat(100));
        let e = Expr::compile(&text, &names, Type::Number).unwrap();
        assert_eq!(e.eval(&[0.0, 2.0, 0.0, 0.0]), 102.0);
    }
}
