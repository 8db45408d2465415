//! Just enough XML-RPC to talk to a ROS master (and a node's slave API) without rosrust: the
//! supervisor must not be a ROS node itself, and must never hang on a master that does not answer.
//! Plain HTTP/1.0 POST over a `TcpStream` with connect and read timeouts; values as [`Value`].

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io::{Read, Write};
use std::net::{TcpStream, ToSocketAddrs};
use std::time::Duration;

/// An XML-RPC value. Base64 and dateTime keep their text (nothing here needs to decode them).
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Int(i32),
    Bool(bool),
    String(String),
    Double(f64),
    Base64(String),
    DateTime(String),
    Array(Vec<Value>),
    Struct(BTreeMap<String, Value>),
    Nil,
}

impl Value {
    pub fn as_i32(&self) -> Option<i32> {
        match self {
            Value::Int(i) => Some(*i),
            _ => None,
        }
    }

    pub fn as_str(&self) -> Option<&str> {
        match self {
            Value::String(s) => Some(s),
            _ => None,
        }
    }

    pub fn as_array(&self) -> Option<&[Value]> {
        match self {
            Value::Array(a) => Some(a),
            _ => None,
        }
    }
}

impl From<&str> for Value {
    fn from(s: &str) -> Self {
        Value::String(s.to_string())
    }
}

/// Why a call failed.
#[derive(Debug, Clone, PartialEq)]
pub enum Error {
    /// No connection, a timeout, or a broken HTTP exchange: the peer is not (or no longer) there.
    Unreachable(String),
    /// The answer is not XML-RPC as expected.
    Malformed(String),
    /// An XML-RPC fault.
    Fault(i32, String),
    /// The ROS API answered with a status code other than 1 (-1: e.g. "parameter not set").
    Ros(i32, String),
}

impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Error::Unreachable(e) => write!(f, "unreachable: {e}"),
            Error::Malformed(e) => write!(f, "malformed answer: {e}"),
            Error::Fault(c, m) => write!(f, "fault {c}: {m}"),
            Error::Ros(c, m) => write!(f, "status {c}: {m}"),
        }
    }
}

impl std::error::Error for Error {}

fn escape(s: &str, out: &mut String) {
    for c in s.chars() {
        match c {
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '&' => out.push_str("&amp;"),
            c => out.push(c),
        }
    }
}

fn encode_value(v: &Value, out: &mut String) {
    out.push_str("<value>");
    match v {
        Value::Int(i) => {
            let _ = write!(out, "<i4>{i}</i4>");
        }
        Value::Bool(b) => {
            let _ = write!(out, "<boolean>{}</boolean>", u8::from(*b));
        }
        Value::String(s) => {
            out.push_str("<string>");
            escape(s, out);
            out.push_str("</string>");
        }
        // `{:?}` prints every finite f64 so that it parses back to the same number.
        Value::Double(d) => {
            let _ = write!(out, "<double>{d:?}</double>");
        }
        Value::Base64(s) => {
            let _ = write!(out, "<base64>{s}</base64>");
        }
        Value::DateTime(s) => {
            let _ = write!(out, "<dateTime.iso8601>{s}</dateTime.iso8601>");
        }
        Value::Array(a) => {
            out.push_str("<array><data>");
            for x in a {
                encode_value(x, out);
            }
            out.push_str("</data></array>");
        }
        Value::Struct(m) => {
            out.push_str("<struct>");
            for (k, x) in m {
                out.push_str("<member><name>");
                escape(k, out);
                out.push_str("</name>");
                encode_value(x, out);
                out.push_str("</member>");
            }
            out.push_str("</struct>");
        }
        Value::Nil => out.push_str("<nil/>"),
    }
    out.push_str("</value>");
}

/// The body of a method call.
pub fn encode_call(method: &str, params: &[Value]) -> String {
    let mut out = String::from("<?xml version=\"1.0\"?><methodCall><methodName>");
    escape(method, &mut out);
    out.push_str("</methodName><params>");
    for p in params {
        out.push_str("<param>");
        encode_value(p, &mut out);
        out.push_str("</param>");
    }
    out.push_str("</params></methodCall>");
    out
}

#[derive(Debug, PartialEq)]
enum Tag<'a> {
    Open(&'a str),
    Close(&'a str),
    Empty(&'a str),
}

struct Parser<'a> {
    s: &'a str,
    pos: usize,
    /// How deep in nested values the parser is (bounded: each level is a recursion).
    depth: usize,
}

/// Deepest nesting of arrays and structs accepted. A ROS master's answers nest a few levels (the
/// param tree, the system state); an answer nested deeper is refused, not parsed into a stack
/// overflow (which aborts the process, supervisor and node with it).
const MAX_DEPTH: usize = 256;

impl<'a> Parser<'a> {
    fn err<T>(&self, what: &str) -> Result<T, Error> {
        Err(Error::Malformed(format!("{what} at byte {}", self.pos)))
    }

    /// Skips whitespace, `<?...?>` and comments.
    fn skip(&mut self) {
        loop {
            let rest = &self.s[self.pos..];
            let trimmed = rest.trim_start();
            self.pos += rest.len() - trimmed.len();
            let end = if trimmed.starts_with("<?") {
                trimmed.find("?>").map(|i| i + 2)
            } else if trimmed.starts_with("<!--") {
                trimmed.find("-->").map(|i| i + 3)
            } else {
                None
            };
            match end {
                Some(n) => self.pos += n,
                None => return,
            }
        }
    }

    fn peek_tag(&mut self) -> Result<(Tag<'a>, usize), Error> {
        self.skip();
        let rest = &self.s[self.pos..];
        if !rest.starts_with('<') {
            return self.err("expected a tag");
        }
        let Some(end) = rest.find('>') else { return self.err("unterminated tag") };
        let inner = &rest[1..end];
        let tag = if let Some(name) = inner.strip_prefix('/') {
            Tag::Close(name.trim())
        } else if let Some(name) = inner.strip_suffix('/') {
            Tag::Empty(name.split_whitespace().next().unwrap_or(""))
        } else {
            Tag::Open(inner.split_whitespace().next().unwrap_or(""))
        };
        Ok((tag, end + 1))
    }

    fn tag(&mut self) -> Result<Tag<'a>, Error> {
        let (t, n) = self.peek_tag()?;
        self.pos += n;
        Ok(t)
    }

    fn expect_open(&mut self, name: &str) -> Result<(), Error> {
        match self.tag()? {
            Tag::Open(n) if n == name => Ok(()),
            t => self.err(&format!("expected <{name}>, found {t:?}")),
        }
    }

    fn expect_close(&mut self, name: &str) -> Result<(), Error> {
        match self.tag()? {
            Tag::Close(n) if n == name => Ok(()),
            t => self.err(&format!("expected </{name}>, found {t:?}")),
        }
    }

    /// Character data up to the next `<`, unescaped (CDATA is not used by XML-RPC peers here).
    fn text(&mut self) -> Result<String, Error> {
        let rest = &self.s[self.pos..];
        let end = rest.find('<').unwrap_or(rest.len());
        self.pos += end;
        unescape(&rest[..end]).ok_or_else(|| Error::Malformed(format!("bad entity before byte {}", self.pos)))
    }

    /// `<value>...</value>`, nested at most [`MAX_DEPTH`] deep.
    fn value(&mut self) -> Result<Value, Error> {
        if self.depth >= MAX_DEPTH {
            return self.err(&format!("values nested more than {MAX_DEPTH} deep"));
        }
        self.depth += 1;
        let v = self.value_here();
        self.depth -= 1;
        v
    }

    fn value_here(&mut self) -> Result<Value, Error> {
        match self.tag()? {
            Tag::Open("value") => {}
            Tag::Empty("value") => return Ok(Value::String(String::new())),
            t => return self.err(&format!("expected <value>, found {t:?}")),
        }
        let start = self.pos;
        let raw = self.text()?;
        // Untyped: the text itself is a string.
        if let (Tag::Close("value"), n) = self.peek_tag()? {
            self.pos += n;
            return Ok(Value::String(raw));
        }
        if !raw.trim().is_empty() {
            self.pos = start;
            return self.err("text before a typed value");
        }
        let v = match self.tag()? {
            Tag::Empty("nil") => Value::Nil,
            Tag::Empty("string") => Value::String(String::new()),
            Tag::Empty("array") => Value::Array(vec![]),
            Tag::Empty("struct") => Value::Struct(BTreeMap::new()),
            Tag::Open(t @ ("i4" | "int" | "i8" | "boolean" | "string" | "double" | "base64" | "dateTime.iso8601")) => {
                let text = self.text()?;
                self.expect_close(t)?;
                match t {
                    "i4" | "int" | "i8" => match text.trim().parse::<i32>() {
                        Ok(i) => Value::Int(i),
                        Err(_) => return self.err(&format!("bad integer {text:?}")),
                    },
                    "boolean" => match text.trim() {
                        "1" => Value::Bool(true),
                        "0" => Value::Bool(false),
                        _ => return self.err(&format!("bad boolean {text:?}")),
                    },
                    "double" => match text.trim().parse::<f64>() {
                        Ok(d) => Value::Double(d),
                        Err(_) => return self.err(&format!("bad double {text:?}")),
                    },
                    "base64" => Value::Base64(text.trim().to_string()),
                    "dateTime.iso8601" => Value::DateTime(text.trim().to_string()),
                    _ => Value::String(text),
                }
            }
            Tag::Open("array") => {
                let mut items = vec![];
                match self.tag()? {
                    Tag::Empty("data") => {}
                    Tag::Open("data") => loop {
                        if let (Tag::Close("data"), n) = self.peek_tag()? {
                            self.pos += n;
                            break;
                        }
                        items.push(self.value()?);
                    },
                    t => return self.err(&format!("expected <data>, found {t:?}")),
                }
                self.expect_close("array")?;
                Value::Array(items)
            }
            Tag::Open("struct") => {
                let mut members = BTreeMap::new();
                loop {
                    match self.tag()? {
                        Tag::Close("struct") => break,
                        Tag::Open("member") => {
                            self.expect_open("name")?;
                            let name = self.text()?;
                            self.expect_close("name")?;
                            let v = self.value()?;
                            self.expect_close("member")?;
                            members.insert(name, v);
                        }
                        t => return self.err(&format!("expected <member>, found {t:?}")),
                    }
                }
                Value::Struct(members)
            }
            t => return self.err(&format!("unknown value type {t:?}")),
        };
        self.expect_close("value")?;
        Ok(v)
    }
}

fn unescape(s: &str) -> Option<String> {
    if !s.contains('&') {
        return Some(s.to_string());
    }
    let mut out = String::with_capacity(s.len());
    let mut rest = s;
    while let Some(i) = rest.find('&') {
        out.push_str(&rest[..i]);
        let after = &rest[i + 1..];
        let end = after.find(';')?;
        let ent = &after[..end];
        let c = match ent {
            "lt" => '<',
            "gt" => '>',
            "amp" => '&',
            "quot" => '"',
            "apos" => '\'',
            _ => {
                let code = if let Some(hex) = ent.strip_prefix("#x").or_else(|| ent.strip_prefix("#X")) {
                    u32::from_str_radix(hex, 16).ok()?
                } else {
                    ent.strip_prefix('#')?.parse::<u32>().ok()?
                };
                char::from_u32(code)?
            }
        };
        out.push(c);
        rest = &after[end + 1..];
    }
    out.push_str(rest);
    Some(out)
}

/// The value of a `<methodResponse>` (its single param), or its fault.
pub fn decode_response(body: &str) -> Result<Value, Error> {
    let mut p = Parser { s: body, pos: 0, depth: 0 };
    p.expect_open("methodResponse")?;
    let v = match p.tag()? {
        Tag::Open("params") => {
            p.expect_open("param")?;
            let v = p.value()?;
            p.expect_close("param")?;
            p.expect_close("params")?;
            v
        }
        Tag::Open("fault") => {
            let v = p.value()?;
            let (code, msg) = match &v {
                Value::Struct(m) => (
                    m.get("faultCode").and_then(Value::as_i32).unwrap_or(0),
                    m.get("faultString").and_then(Value::as_str).unwrap_or("").to_string(),
                ),
                _ => (0, format!("{v:?}")),
            };
            return Err(Error::Fault(code, msg));
        }
        t => return p.err(&format!("expected <params> or <fault>, found {t:?}")),
    };
    p.expect_close("methodResponse")?;
    Ok(v)
}

/// `http://host:port[/path]` split into host, port and path.
pub fn parse_uri(uri: &str) -> Option<(String, u16, String)> {
    let rest = uri.strip_prefix("http://")?;
    let (authority, path) = match rest.find('/') {
        Some(i) => (&rest[..i], &rest[i..]),
        None => (rest, "/"),
    };
    let (host, port) = match authority.rsplit_once(':') {
        Some((h, p)) => (h, p.parse().ok()?),
        None => (authority, 80),
    };
    if host.is_empty() {
        return None;
    }
    Some((host.trim_start_matches('[').trim_end_matches(']').to_string(), port, path.to_string()))
}

/// A method call on `uri`, with `timeout` for the connection and for each read and write.
pub fn call(uri: &str, method: &str, params: &[Value], timeout: Duration) -> Result<Value, Error> {
    let (host, port, path) = parse_uri(uri).ok_or_else(|| Error::Unreachable(format!("bad URI {uri:?}")))?;
    let unreachable = |e: std::io::Error| Error::Unreachable(format!("{uri}: {e}"));
    let addr = (host.as_str(), port)
        .to_socket_addrs()
        .map_err(unreachable)?
        .next()
        .ok_or_else(|| Error::Unreachable(format!("{uri}: no address")))?;
    let mut stream = TcpStream::connect_timeout(&addr, timeout).map_err(unreachable)?;
    stream.set_read_timeout(Some(timeout)).map_err(unreachable)?;
    stream.set_write_timeout(Some(timeout)).map_err(unreachable)?;
    let body = encode_call(method, params);
    let request = format!(
        "POST {path} HTTP/1.0\r\nHost: {host}:{port}\r\nUser-Agent: miro_rl-supervisor\r\nContent-Type: text/xml\r\nContent-Length: {}\r\n\r\n{body}",
        body.len()
    );
    stream.write_all(request.as_bytes()).map_err(unreachable)?;
    let mut raw = Vec::new();
    let mut buf = [0u8; 8192];
    let mut want: Option<usize> = None;
    loop {
        let n = match stream.read(&mut buf) {
            Ok(n) => n,
            Err(e) if raw.is_empty() => return Err(unreachable(e)),
            Err(e) => return Err(unreachable(e)),
        };
        if n == 0 {
            break;
        }
        raw.extend_from_slice(&buf[..n]);
        if want.is_none() {
            if let Some(i) = find(&raw, b"\r\n\r\n") {
                let head = String::from_utf8_lossy(&raw[..i]).to_ascii_lowercase();
                let len = head
                    .lines()
                    .find_map(|l| l.strip_prefix("content-length:").and_then(|v| v.trim().parse::<usize>().ok()));
                want = len.map(|l| i + 4 + l);
            }
        }
        if want.is_some_and(|w| raw.len() >= w) {
            break;
        }
    }
    let Some(i) = find(&raw, b"\r\n\r\n") else {
        return Err(Error::Unreachable(format!("{uri}: the HTTP answer ended before its body")));
    };
    let status = String::from_utf8_lossy(&raw[..i]);
    let code = status.split_whitespace().nth(1).unwrap_or("");
    if code != "200" {
        return Err(Error::Malformed(format!("{uri}: HTTP status {code}")));
    }
    let end = want.unwrap_or(raw.len()).min(raw.len());
    let body = std::str::from_utf8(&raw[i + 4..end]).map_err(|e| Error::Malformed(format!("{uri}: {e}")))?;
    decode_response(body)
}

fn find(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).position(|w| w == needle)
}

/// A ROS API call: the answer `[code, status message, value]`, `value` when `code` is 1.
pub fn ros_call(uri: &str, method: &str, params: &[Value], timeout: Duration) -> Result<Value, Error> {
    let v = call(uri, method, params, timeout)?;
    match v {
        Value::Array(mut a) if a.len() == 3 => {
            let value = a.pop().unwrap();
            let msg = a.pop().and_then(|m| m.as_str().map(str::to_string)).unwrap_or_default();
            match a[0] {
                Value::Int(1) => Ok(value),
                Value::Int(c) => Err(Error::Ros(c, msg)),
                ref other => Err(Error::Malformed(format!("status code {other:?}"))),
            }
        }
        other => Err(Error::Malformed(format!("not a [code, message, value] answer: {other:?}"))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn roundtrip(v: Value) {
        let call = encode_call("m", std::slice::from_ref(&v));
        // A call's params parse like a response's.
        let body = call
            .replace("<methodCall><methodName>m</methodName>", "<methodResponse>")
            .replace("</methodCall>", "</methodResponse>");
        assert_eq!(decode_response(&body).unwrap(), v, "{body}");
    }

    #[test]
    fn values_roundtrip() {
        let mut m = BTreeMap::new();
        m.insert("a <&> b".to_string(), Value::Double(0.1));
        m.insert("n".to_string(), Value::Array(vec![Value::Int(-3), Value::Bool(true), Value::String("".into())]));
        m.insert("s".to_string(), Value::Struct(BTreeMap::new()));
        m.insert("e".to_string(), Value::Array(vec![]));
        roundtrip(Value::Struct(m));
        roundtrip(Value::String("x < y & z > w".into()));
        roundtrip(Value::Double(-1.5e-300));
        roundtrip(Value::Int(i32::MIN));
        roundtrip(Value::Nil);
    }

    #[test]
    fn decodes_what_rosmaster_sends() {
        // As Python's xmlrpc.client writes it (untyped strings, <int>, whitespace).
        let body = "<?xml version='1.0'?>\n<methodResponse>\n<params>\n<param>\n<value><array><data>\n\
            <value><int>1</int></value>\n<value><string>Parameter [/x]</string></value>\n\
            <value><struct>\n<member>\n<name>rate</name>\n<value><double>2.5</double></value>\n</member>\n\
            <member>\n<name>on</name>\n<value><boolean>0</boolean></value>\n</member>\n\
            <member>\n<name>who</name>\n<value>alice &amp; bob &#233;</value>\n</member>\n\
            </struct></value>\n</data></array></value>\n</param>\n</params>\n</methodResponse>\n";
        let v = decode_response(body).unwrap();
        let a = v.as_array().unwrap();
        assert_eq!(a[0], Value::Int(1));
        let Value::Struct(m) = &a[2] else { panic!("{v:?}") };
        assert_eq!(m["rate"], Value::Double(2.5));
        assert_eq!(m["on"], Value::Bool(false));
        assert_eq!(m["who"], Value::String("alice & bob \u{e9}".into()));
    }

    #[test]
    fn faults_and_garbage_are_errors() {
        let fault = "<methodResponse><fault><value><struct><member><name>faultCode</name><value><int>4</int>\
            </value></member><member><name>faultString</name><value><string>no</string></value></member>\
            </struct></value></fault></methodResponse>";
        assert_eq!(decode_response(fault), Err(Error::Fault(4, "no".into())));
        for bad in [
            "",
            "<methodResponse>",
            "<methodResponse><params><param><value><int>x</int></value></param></params></methodResponse>",
            "<methodResponse><params><param><value><i4>99999999999</i4></value></param></params></methodResponse>",
            "<methodResponse><params><param><value><foo>1</foo></value></param></params></methodResponse>",
            "<methodResponse><params><param><value>&bogus;</value></param></params></methodResponse>",
            "<methodResponse><params><param><value><array><data><value>",
        ] {
            assert!(matches!(decode_response(bad), Err(Error::Malformed(_))), "{bad:?}");
        }
    }

    #[test]
    fn deep_nesting_is_refused_not_a_stack_overflow() {
        // Found by fuzzing decode_response (a copy, in a scratch crate): an answer of 200 000
        // nested arrays (8.6 MB) overflowed the stack, which aborts the supervisor.
        let nested = |depth: usize| {
            format!(
                "<methodResponse><params><param>{}<value><int>1</int></value>{}</param></params></methodResponse>",
                "<value><array><data>".repeat(depth),
                "</data></array></value>".repeat(depth)
            )
        };
        let ok = decode_response(&nested(MAX_DEPTH - 1)).unwrap();
        assert!(matches!(ok, Value::Array(_)));
        let e = decode_response(&nested(200_000)).unwrap_err();
        assert!(matches!(&e, Error::Malformed(m) if m.contains("nested")), "{e}");
    }

    #[test]
    fn uris() {
        assert_eq!(parse_uri("http://localhost:11311/"), Some(("localhost".into(), 11311, "/".into())));
        assert_eq!(parse_uri("http://host:1"), Some(("host".into(), 1, "/".into())));
        assert_eq!(parse_uri("http://[::1]:5/RPC2"), Some(("::1".into(), 5, "/RPC2".into())));
        assert_eq!(parse_uri("https://x:1/"), None);
        assert_eq!(parse_uri("http://:1/"), None);
    }

    #[test]
    fn nobody_listening_is_unreachable() {
        let port = std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
        let r = call(&format!("http://127.0.0.1:{port}/"), "getPid", &[], Duration::from_millis(300));
        assert!(matches!(r, Err(Error::Unreachable(_))), "{r:?}");
    }
}
