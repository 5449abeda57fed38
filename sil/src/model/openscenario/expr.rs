//! Parameter references and expressions of OpenSCENARIO 1.2 attribute values (§ 9.1
//! "Parameters" and § 9.2 "Expressions" of the standard): `$Name`, and `${…}` with numbers,
//! parameters, `+ - * / %`, unary minus and parentheses. Functions and logical operators are
//! outside the subset the SIL reads and are refused by name.

use std::collections::BTreeMap;

/// Declared parameters by name, their values evaluated.
pub type Params = BTreeMap<String, f64>;

/// The number an attribute's text stands for: a literal, `$Name` or `${expression}`.
pub fn value(text: &str, params: &Params) -> Result<f64, String> {
    let t = text.trim();
    if let Some(inner) = t.strip_prefix("${").and_then(|r| r.strip_suffix('}')) {
        return eval(inner, params);
    }
    if let Some(name) = t.strip_prefix('$') {
        return lookup(name, params);
    }
    t.parse::<f64>()
        .map_err(|_| format!("`{text}` is not a number, a $parameter or a ${{expression}}"))
}

fn lookup(name: &str, params: &Params) -> Result<f64, String> {
    params
        .get(name)
        .copied()
        .ok_or_else(|| format!("parameter `{name}` is not declared"))
}

#[derive(Clone, Debug, PartialEq)]
enum Token {
    Num(f64),
    Param(String),
    Op(char),
}

fn tokens(s: &str) -> Result<Vec<Token>, String> {
    let chars: Vec<char> = s.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        if c.is_whitespace() {
            i += 1;
        } else if "+-*/%()".contains(c) {
            out.push(Token::Op(c));
            i += 1;
        } else if c == '$' || c.is_ascii_alphabetic() || c == '_' {
            let start = i + usize::from(c == '$');
            let mut j = start;
            while j < chars.len() && (chars[j].is_ascii_alphanumeric() || chars[j] == '_') {
                j += 1;
            }
            let word: String = chars[start..j].iter().collect();
            if c != '$' {
                return Err(format!(
                    "`{word}` in `{s}`: functions and logical operators are outside the subset (numbers, $parameters, + - * / %, parentheses)"
                ));
            }
            out.push(Token::Param(word));
            i = j;
        } else if c.is_ascii_digit() || c == '.' {
            let mut j = i;
            while j < chars.len()
                && (chars[j].is_ascii_digit()
                    || chars[j] == '.'
                    || chars[j] == 'e'
                    || chars[j] == 'E'
                    || ((chars[j] == '-' || chars[j] == '+')
                        && (chars[j - 1] == 'e' || chars[j - 1] == 'E')))
            {
                j += 1;
            }
            let lit: String = chars[i..j].iter().collect();
            let x = lit
                .parse::<f64>()
                .map_err(|_| format!("`{lit}` in `{s}` is not a number"))?;
            out.push(Token::Num(x));
            i = j;
        } else {
            return Err(format!("`{c}` in `{s}` is outside the expression subset"));
        }
    }
    Ok(out)
}

/// A recursive-descent evaluator over the tokens.
struct Parser<'a> {
    toks: Vec<Token>,
    at: usize,
    params: &'a Params,
    text: &'a str,
}

impl Parser<'_> {
    fn peek(&self) -> Option<&Token> {
        self.toks.get(self.at)
    }

    fn op(&mut self, ops: &str) -> Option<char> {
        match self.peek() {
            Some(Token::Op(c)) if ops.contains(*c) => {
                let c = *c;
                self.at += 1;
                Some(c)
            }
            _ => None,
        }
    }

    fn expr(&mut self) -> Result<f64, String> {
        let mut x = self.term()?;
        while let Some(c) = self.op("+-") {
            let y = self.term()?;
            x = if c == '+' { x + y } else { x - y };
        }
        Ok(x)
    }

    fn term(&mut self) -> Result<f64, String> {
        let mut x = self.unary()?;
        while let Some(c) = self.op("*/%") {
            let y = self.unary()?;
            x = match c {
                '*' => x * y,
                '/' => x / y,
                _ => x % y,
            };
        }
        Ok(x)
    }

    fn unary(&mut self) -> Result<f64, String> {
        if self.op("-").is_some() {
            return Ok(-self.unary()?);
        }
        self.primary()
    }

    fn primary(&mut self) -> Result<f64, String> {
        let tok = self.peek().cloned();
        self.at += 1;
        match tok {
            Some(Token::Num(x)) => Ok(x),
            Some(Token::Param(name)) => lookup(&name, self.params),
            Some(Token::Op('(')) => {
                let x = self.expr()?;
                match self.op(")") {
                    Some(_) => Ok(x),
                    None => Err(format!("`{}`: a `(` is not closed", self.text)),
                }
            }
            _ => Err(format!("`{}` is not a complete expression", self.text)),
        }
    }
}

/// The value of an expression (the text inside `${…}`).
pub fn eval(s: &str, params: &Params) -> Result<f64, String> {
    let mut p = Parser {
        toks: tokens(s)?,
        at: 0,
        params,
        text: s,
    };
    let x = p.expr()?;
    if p.at != p.toks.len() {
        return Err(format!("`{s}` has more after its expression"));
    }
    if !x.is_finite() {
        return Err(format!("`{s}` is not finite"));
    }
    Ok(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn evaluates_the_subset_with_precedence() {
        let mut p = Params::new();
        p.insert("V".into(), 50.0);
        assert_eq!(value("${$V / 3.6}", &p), Ok(50.0 / 3.6));
        assert_eq!(
            value("${-2.95 - $V / 3.6 * 10}", &p),
            Ok(-2.95 - 50.0 / 3.6 * 10.0)
        );
        assert_eq!(value("${-1 * (2 + 3) * 2}", &p), Ok(-10.0));
        assert_eq!(value("$V", &p), Ok(50.0));
        assert_eq!(value(" 1.5e1 ", &p), Ok(15.0));
        assert!(value("${sqrt(4)}", &p).unwrap_err().contains("sqrt"));
        assert!(value("$W", &p).unwrap_err().contains("`W` is not declared"));
        assert!(value("${(1 + 2}", &p).is_err());
        assert!(value("${1 / 0}", &p).is_err());
    }
}
