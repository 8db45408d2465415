//! Just enough XML-RPC to talk to a ROS master (and a node's slave API) without rosrust: the
//! supervisor must not be a ROS node itself, and must never hang on a master that does not answer.
//!
//! The XML (values, calls, responses, faults) is the `dxr` crate's; the transport is ours: plain
//! HTTP/1.0 POST over a `TcpStream` with connect, read and write timeouts. Not `xml-rpc` (in
//! Cargo.lock through rosrust): its `Client` sets no timeouts and lets none be set (a master
//! that accepts and never answers would hang the supervisor), and its XML encoder and parser
//! are private, so they cannot be put behind a transport that has timeouts. `dxr`'s client
//! (`dxr_client`) brings an async HTTP stack; its XML types are all that is needed here. An
//! answer is measured before `dxr` parses it: nesting deeper than [`MAX_DEPTH`] is refused, not
//! parsed into a stack overflow.

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::io::{Read, Write};
use std::net::{TcpStream, ToSocketAddrs};
use std::time::Duration;

/// An XML-RPC value, shaped like a ROS parameter tree (structs are ordered maps).
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Int(i32),
    Bool(bool),
    String(String),
    Double(f64),
    Base64(Vec<u8>),
    DateTime(dxr::DateTime),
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

impl From<&Value> for dxr::Value {
    fn from(v: &Value) -> Self {
        match v {
            Value::Int(i) => dxr::Value::Integer(*i),
            Value::Bool(b) => dxr::Value::Boolean(*b),
            Value::String(s) => dxr::Value::String(s.clone()),
            Value::Double(d) => dxr::Value::Double(*d),
            Value::Base64(b) => dxr::Value::Base64(b.clone()),
            Value::DateTime(t) => dxr::Value::DateTime(*t),
            Value::Array(a) => dxr::Value::Array(a.iter().map(Into::into).collect()),
            Value::Struct(m) => dxr::Value::Struct(m.iter().map(|(k, v)| (k.clone(), v.into())).collect()),
            Value::Nil => dxr::Value::Nil,
        }
    }
}

impl TryFrom<dxr::Value> for Value {
    type Error = Error;

    /// Refuses an `i8` outside `i32` (a ROS master never sends one) and types `dxr` may add.
    fn try_from(v: dxr::Value) -> Result<Self, Error> {
        Ok(match v {
            dxr::Value::Integer(i) => Value::Int(i),
            dxr::Value::Long(l) => {
                Value::Int(i32::try_from(l).map_err(|_| Error::Malformed(format!("integer {l} out of range")))?)
            }
            dxr::Value::Boolean(b) => Value::Bool(b),
            dxr::Value::String(s) => Value::String(s),
            dxr::Value::Double(d) => Value::Double(d),
            dxr::Value::Base64(b) => Value::Base64(b),
            dxr::Value::DateTime(t) => Value::DateTime(t),
            dxr::Value::Array(a) => Value::Array(a.into_iter().map(Value::try_from).collect::<Result<_, _>>()?),
            dxr::Value::Struct(m) => {
                Value::Struct(m.into_iter().map(|(k, v)| Ok((k, Value::try_from(v)?))).collect::<Result<_, Error>>()?)
            }
            dxr::Value::Nil => Value::Nil,
            other => return Err(Error::Malformed(format!("unsupported value {other:?}"))),
        })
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

/// The body of a method call.
pub fn encode_call(method: &str, params: &[Value]) -> Result<String, Error> {
    let call = dxr::MethodCall { name: Cow::Borrowed(method), params: params.iter().map(Into::into).collect() };
    let xml = call.to_xml().map_err(|e| Error::Malformed(format!("cannot encode {method}: {e}")))?;
    Ok(format!("<?xml version=\"1.0\"?>{xml}"))
}

/// Deepest nesting of values accepted (a scalar is 1 deep, an array of scalars 2, ...). A ROS
/// master's answers nest a few levels (the param tree, the system state); an answer nested
/// deeper is refused, not parsed into a stack overflow (which aborts the process, supervisor and
/// node with it). `dxr` parses through `quick-xml`'s deserializer, whose own recursion limit
/// (128 serde levels, about 42 values deep) refuses deeper answers too, but with an error that
/// does not say why: this bound is below it, and a test keeps it so.
pub const MAX_DEPTH: usize = 32;

/// XML elements open at once at the deepest legitimate point of an answer: `methodResponse`,
/// `params`, `param`, three per nesting level (`value`, `array`, `data` or `value`, `struct`,
/// `member`), then the innermost `value` and its type; and a margin.
const MAX_ELEMENTS: usize = 3 * MAX_DEPTH + 8;

/// Refuses a document whose values nest deeper than [`MAX_DEPTH`] (or whose elements nest deeper
/// than any XML-RPC answer's), reading it once without recursion.
fn shallow_enough(body: &str) -> Result<(), Error> {
    use quick_xml::events::Event as X;
    let mut reader = quick_xml::Reader::from_str(body);
    // Open elements, and open `<value>` elements among them.
    let (mut elements, mut values) = (0usize, 0usize);
    loop {
        match reader.read_event() {
            Ok(X::Start(e)) => {
                elements += 1;
                if e.name().as_ref() == "value" {
                    values += 1;
                }
                if values > MAX_DEPTH || elements > MAX_ELEMENTS {
                    return Err(Error::Malformed(format!(
                        "values nested more than {MAX_DEPTH} deep (at byte {})",
                        reader.buffer_position()
                    )));
                }
            }
            Ok(X::End(e)) => {
                elements = elements.saturating_sub(1);
                if e.name().as_ref() == "value" {
                    values = values.saturating_sub(1);
                }
            }
            Ok(X::Eof) => return Ok(()),
            Ok(_) => {}
            Err(e) => return Err(Error::Malformed(format!("{e} at byte {}", reader.error_position()))),
        }
    }
}

/// At most this much of a refused answer is quoted in the error.
const QUOTE: usize = 120;

fn quote(body: &str) -> String {
    match body.char_indices().nth(QUOTE) {
        Some((i, _)) => format!("{:?}...", &body[..i]),
        None => format!("{body:?}"),
    }
}

/// The value of a `<methodResponse>` (its single param), or its fault.
pub fn decode_response(body: &str) -> Result<Value, Error> {
    shallow_enough(body)?;
    match dxr::MethodResponse::from_xml(body) {
        Ok(r) => Value::try_from(r.value),
        Err(_) => match dxr::FaultResponse::from_xml(body) {
            Ok(f) => Err(Error::Fault(f.fault.code(), f.fault.string().to_string())),
            Err(_) => Err(Error::Malformed(format!("not an XML-RPC response: {}", quote(body)))),
        },
    }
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

/// The largest answer read (a ROS master's are a few kB; this bounds what a broken peer costs).
pub const MAX_ANSWER: usize = 16 << 20;

/// A method call on `uri`, with `timeout` for the connection and for each read and write.
pub fn call(uri: &str, method: &str, params: &[Value], timeout: Duration) -> Result<Value, Error> {
    let (host, port, path) = parse_uri(uri).ok_or_else(|| Error::Unreachable(format!("bad URI {uri:?}")))?;
    let unreachable = |e: std::io::Error| Error::Unreachable(format!("{uri}: {e}"));
    let addr = (host.as_str(), port)
        .to_socket_addrs()
        .map_err(unreachable)?
        .next()
        .ok_or_else(|| Error::Unreachable(format!("{uri}: no address")))?;
    let body = encode_call(method, params)?;
    let mut stream = TcpStream::connect_timeout(&addr, timeout).map_err(unreachable)?;
    stream.set_read_timeout(Some(timeout)).map_err(unreachable)?;
    stream.set_write_timeout(Some(timeout)).map_err(unreachable)?;
    let request = format!(
        "POST {path} HTTP/1.0\r\nHost: {host}:{port}\r\nUser-Agent: miro_rl-supervisor\r\nContent-Type: text/xml\r\nContent-Length: {}\r\n\r\n{body}",
        body.len()
    );
    stream.write_all(request.as_bytes()).map_err(unreachable)?;
    let mut raw = Vec::new();
    let mut buf = [0u8; 8192];
    let mut want: Option<usize> = None;
    loop {
        let n = stream.read(&mut buf).map_err(unreachable)?;
        if n == 0 {
            break;
        }
        raw.extend_from_slice(&buf[..n]);
        if raw.len() > MAX_ANSWER {
            return Err(Error::Malformed(format!("{uri}: an answer over {MAX_ANSWER} bytes")));
        }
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
            let value = a.pop().unwrap_or(Value::Nil);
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

    /// A call's params as the body of a response (they parse alike).
    pub(crate) fn as_response(call: &str) -> String {
        let start = call.find("<params>").expect("a call has <params>");
        let end = call.rfind("</params>").expect("a call has </params>") + "</params>".len();
        format!("<methodResponse>{}</methodResponse>", &call[start..end])
    }

    fn roundtrip(v: Value) {
        let body = as_response(&encode_call("m", std::slice::from_ref(&v)).unwrap());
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
        roundtrip(Value::String("  spaced \n".into()));
        roundtrip(Value::Double(-1.5e-300));
        roundtrip(Value::Int(i32::MIN));
        roundtrip(Value::Base64(vec![0, 1, 254, 255]));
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
        let small = "<methodResponse><params><param><value><i8>-7</i8></value></param></params></methodResponse>";
        assert_eq!(decode_response(small), Ok(Value::Int(-7)));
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
            "<methodResponse><params><param><value><i8>99999999999</i8></value></param></params></methodResponse>",
            "<methodResponse><params><param><value><foo>1</foo></value></param></params></methodResponse>",
            "<methodResponse><params><param><value>&bogus;</value></param></params></methodResponse>",
            "<methodResponse><params><param><value><array><data><value>",
        ] {
            assert!(matches!(decode_response(bad), Err(Error::Malformed(_))), "{bad:?}");
        }
    }

    /// An answer whose one value is `depth` values deep: arrays (or structs) around an int.
    fn nested(depth: usize, structs: bool) -> String {
        let (open, close) = if structs {
            ("<value><struct><member><name>a</name>", "</member></struct></value>")
        } else {
            ("<value><array><data>", "</data></array></value>")
        };
        format!(
            "<methodResponse><params><param>{}<value><int>1</int></value>{}</param></params></methodResponse>",
            open.repeat(depth - 1),
            close.repeat(depth - 1)
        )
    }

    #[test]
    fn deep_nesting_is_refused_not_a_stack_overflow() {
        // Found by fuzzing the hand-written parser this crate replaced: an answer of 200 000
        // nested arrays (8.6 MB) overflowed the stack, which aborts the supervisor.
        for structs in [false, true] {
            // As deep as accepted: parsed, by dxr too (its own recursion limit is not lower).
            let mut v = decode_response(&nested(MAX_DEPTH, structs)).unwrap();
            for _ in 1..MAX_DEPTH {
                v = match v {
                    Value::Array(mut a) if a.len() == 1 => a.remove(0),
                    Value::Struct(mut m) if m.len() == 1 => m.remove("a").unwrap(),
                    other => panic!("{other:?}"),
                };
            }
            assert_eq!(v, Value::Int(1));
            for depth in [MAX_DEPTH + 1, MAX_DEPTH + 20, 200_000] {
                let e = decode_response(&nested(depth, structs)).unwrap_err();
                assert!(matches!(&e, Error::Malformed(m) if m.contains("nested")), "{depth}: {e}");
            }
        }
        // Deep elements that are not values at all are refused before any parsing as well.
        let bomb = format!("<methodResponse>{}{}</methodResponse>", "<x>".repeat(200_000), "</x>".repeat(200_000));
        let e = decode_response(&bomb).unwrap_err();
        assert!(matches!(&e, Error::Malformed(m) if m.contains("nested")), "{e}");
    }

    #[test]
    fn a_deep_answer_from_a_peer_is_refused() {
        // The hostile master of the regression, over HTTP: the call fails cleanly.
        let (uri, h) = peer(Some(http("200 OK", &nested(200_000, false))));
        let r = call(&uri, "getParam", &[], Duration::from_secs(5));
        assert!(matches!(&r, Err(Error::Malformed(m)) if m.contains("nested")), "{r:?}");
        h.join().unwrap();
    }

    #[test]
    fn a_refused_answer_is_quoted_short() {
        let junk = "x".repeat(100_000);
        let Err(Error::Malformed(m)) = decode_response(&junk) else { panic!("junk decoded") };
        assert!(m.len() < 300, "{} bytes of error", m.len());
    }

    #[test]
    fn uris() {
        assert_eq!(parse_uri("http://localhost:11311/"), Some(("localhost".into(), 11311, "/".into())));
        assert_eq!(parse_uri("http://host:1"), Some(("host".into(), 1, "/".into())));
        assert_eq!(parse_uri("http://[::1]:5/RPC2"), Some(("::1".into(), 5, "/RPC2".into())));
        assert_eq!(parse_uri("https://x:1/"), None);
        assert_eq!(parse_uri("http://:1/"), None);
    }

    /// A one-connection HTTP peer that answers `answer` (or nothing, when `None`) to the request.
    fn peer(answer: Option<String>) -> (String, std::thread::JoinHandle<String>) {
        let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
        let uri = format!("http://{}/", listener.local_addr().unwrap());
        let h = std::thread::spawn(move || {
            let (mut s, _) = listener.accept().unwrap();
            s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
            let mut got = Vec::new();
            let mut buf = [0u8; 4096];
            while !String::from_utf8_lossy(&got).contains("</methodCall>") {
                match s.read(&mut buf) {
                    Ok(0) | Err(_) => break,
                    Ok(n) => got.extend_from_slice(&buf[..n]),
                }
            }
            match answer {
                Some(a) => s.write_all(a.as_bytes()).unwrap(),
                // A hung peer: holds the connection, says nothing, until the caller gives up.
                None => {
                    while let Ok(n) = s.read(&mut buf) {
                        if n == 0 {
                            break;
                        }
                    }
                }
            }
            String::from_utf8_lossy(&got).into_owned()
        });
        (uri, h)
    }

    fn http(status: &str, body: &str) -> String {
        format!("HTTP/1.0 {status}\r\nContent-Type: text/xml\r\nContent-Length: {}\r\n\r\n{body}", body.len())
    }

    fn ros_answer(code: i32, value: Value) -> String {
        let params = [Value::Array(vec![Value::Int(code), "msg".into(), value])];
        as_response(&encode_call("m", &params).unwrap())
    }

    #[test]
    fn ros_calls_over_http() {
        let (uri, h) = peer(Some(http("200 OK", &ros_answer(1, Value::Int(42)))));
        assert_eq!(ros_call(&uri, "getPid", &["/me".into()], Duration::from_secs(5)), Ok(Value::Int(42)));
        let request = h.join().unwrap();
        assert!(request.starts_with("POST / HTTP/1.0\r\n"), "{request}");
        assert!(request.contains("<methodName>getPid</methodName>"), "{request}");
        assert!(request.contains("/me"), "{request}");

        let (uri, h) = peer(Some(http("200 OK", &ros_answer(-1, Value::Int(0)))));
        let r = ros_call(&uri, "getParam", &[], Duration::from_secs(5));
        assert_eq!(r, Err(Error::Ros(-1, "msg".into())));
        h.join().unwrap();

        let (uri, h) = peer(Some(http("500 Internal Server Error", "")));
        let r = call(&uri, "getPid", &[], Duration::from_secs(5));
        assert!(matches!(&r, Err(Error::Malformed(m)) if m.contains("500")), "{r:?}");
        h.join().unwrap();
    }

    #[test]
    fn a_peer_that_never_answers_is_unreachable_after_the_timeout() {
        let (uri, h) = peer(None);
        let r = call(&uri, "getPid", &[], Duration::from_millis(200));
        assert!(matches!(r, Err(Error::Unreachable(_))), "{r:?}");
        h.join().unwrap();
    }

    #[test]
    fn nobody_listening_is_unreachable() {
        let port = std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
        let r = call(&format!("http://127.0.0.1:{port}/"), "getPid", &[], Duration::from_millis(300));
        assert!(matches!(r, Err(Error::Unreachable(_))), "{r:?}");
    }
}
