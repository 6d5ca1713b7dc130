//! The wire format between the assembly controller and the vision service (chapter 6.1):
//! one ASCII line per request and per reply, framed as in NMEA 0183,
//! `$<body>*<CS>\r\n`, where `CS` is two upper-case hex digits, the XOR of every byte of
//! `<body>`.
//!
//! - Request: `$SENDINF#<ZONE>*<CS>` (acquire zone 1 or 2 and send what is there) or
//!   `$RESEND#<ZONE>*<CS>` (the last reply of that zone again, byte for byte).
//! - Reply: `$INF#<ZONE>,<N>[,<TYPE>,<X_mm>,<Y_mm>,<PHI_deg>,<Z_mm>,<ID>]...*<CS>`, or
//!   `$ERR#<ZONE or ->,<CODE>,<text>*<CS>`.
//!
//! A line ends with `\r\n`; a bare `\n` is accepted too (a person typing into `nc`). The
//! format is documented for people in `docs/protocol.md`. Pure: no I/O here.

use crate::shape::Class;
use std::fmt::Write as _;

/// The longest request line the service reads, in bytes, its `\r\n` included; a longer
/// one is answered with [`ErrorCode::TooLong`].
pub const MAX_LINE_BYTES: usize = 256;

/// The longest reply line a client accepts, in bytes (a zone with dozens of parts fits).
pub const MAX_REPLY_BYTES: usize = 16 * 1024;

/// The longest error text a reply carries, in bytes; longer texts are cut.
pub const MAX_ERROR_TEXT_BYTES: usize = 160;

/// The NMEA 0183 checksum: the XOR of every byte of the body (between `$` and `*`).
pub fn checksum(body: &[u8]) -> u8 {
    body.iter().fold(0, |cs, b| cs ^ b)
}

/// Frames a body as a full line: `$`, the body, `*`, its checksum, `\r\n`.
fn frame(body: &str) -> String {
    format!("${body}*{:02X}\r\n", checksum(body.as_bytes()))
}

/// What the controller asks the vision service for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum RequestKind {
    /// `SENDINF`: acquire a frame of the zone and send the parts found in it.
    SendInf,
    /// `RESEND`: send the last reply for the zone again, without a new frame.
    Resend,
}

impl RequestKind {
    /// The command's name on the wire.
    pub fn name(self) -> &'static str {
        match self {
            RequestKind::SendInf => "SENDINF",
            RequestKind::Resend => "RESEND",
        }
    }
}

/// One request of the controller.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Request {
    /// What is asked.
    pub command: RequestKind,
    /// Of which zone: 1 (the conveyor) or 2 (the assembly area).
    pub zone: u8,
}

impl Request {
    /// The request `SENDINF` of `zone`.
    pub fn send_inf(zone: u8) -> Request {
        Request {
            command: RequestKind::SendInf,
            zone,
        }
    }

    /// The request `RESEND` of `zone`.
    pub fn resend(zone: u8) -> Request {
        Request {
            command: RequestKind::Resend,
            zone,
        }
    }

    /// The request as a full line, e.g. `$SENDINF#1*4F\r\n`.
    pub fn to_line(&self) -> String {
        frame(&format!("{}#{}", self.command.name(), self.zone))
    }
}

/// The error codes of an `ERR` reply.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ErrorCode {
    /// `CHECKSUM`: the request's checksum does not match its body.
    Checksum,
    /// `SYNTAX`: the line is not a request (framing, command, characters, unfinished).
    Syntax,
    /// `ZONE`: the zone is not 1 or 2.
    Zone,
    /// `TOOLONG`: the line is longer than [`MAX_LINE_BYTES`].
    TooLong,
    /// `NODATA`: `RESEND` of a zone that no `SENDINF` has been answered for yet.
    NoData,
    /// `VISION`: no frame of the zone, no zone frame (LEDs) in it, or no part found.
    Vision,
    /// `BUSY`: the server closes this connection to make room for another (it was idle
    /// longest), or refuses a new one because every connection is in the middle of a line.
    Busy,
}

impl ErrorCode {
    /// Every code, in the order of the documentation.
    pub const ALL: [ErrorCode; 7] = [
        ErrorCode::Checksum,
        ErrorCode::Syntax,
        ErrorCode::Zone,
        ErrorCode::TooLong,
        ErrorCode::NoData,
        ErrorCode::Vision,
        ErrorCode::Busy,
    ];

    /// The code's name on the wire.
    pub fn name(self) -> &'static str {
        match self {
            ErrorCode::Checksum => "CHECKSUM",
            ErrorCode::Syntax => "SYNTAX",
            ErrorCode::Zone => "ZONE",
            ErrorCode::TooLong => "TOOLONG",
            ErrorCode::NoData => "NODATA",
            ErrorCode::Vision => "VISION",
            ErrorCode::Busy => "BUSY",
        }
    }

    /// The code of a wire name, `None` for an unknown one.
    pub fn from_name(name: &str) -> Option<ErrorCode> {
        ErrorCode::ALL.into_iter().find(|c| c.name() == name)
    }
}

/// Why a request line was refused: what the `ERR` reply to it says.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{} (zone {}): {text}", code.name(), zone.map_or("-".to_string(), |z| z.to_string()))]
pub struct ProtocolError {
    /// The zone the request concerned, when it could be read (and is 1 or 2).
    pub zone: Option<u8>,
    /// The error code.
    pub code: ErrorCode,
    /// A short explanation for people.
    pub text: String,
}

impl ProtocolError {
    fn new(zone: Option<u8>, code: ErrorCode, text: impl Into<String>) -> Self {
        ProtocolError {
            zone,
            code,
            text: text.into(),
        }
    }

    /// The `ERR` reply that answers this error.
    pub fn to_reply(&self) -> Reply {
        Reply::Err {
            zone: self.zone,
            code: self.code,
            text: self.text.clone(),
        }
    }
}

/// The line without its terminator: one `\n`, and the `\r` before it if any.
fn strip_line_end(line: &[u8]) -> &[u8] {
    let line = line.strip_suffix(b"\n").unwrap_or(line);
    line.strip_suffix(b"\r").unwrap_or(line)
}

/// Why a framed line (`$body*CS`) could not be opened.
enum FrameFault {
    Syntax(String),
    Checksum { sent: u8, computed: u8 },
}

/// Checks the framing and the checksum of a line (terminator already stripped) and
/// returns its body.
fn unframe(line: &[u8]) -> Result<&str, FrameFault> {
    if line.is_empty() {
        return Err(FrameFault::Syntax("empty line".into()));
    }
    if let Some(&b) = line.iter().find(|&&b| !(0x20..0x7f).contains(&b)) {
        return Err(FrameFault::Syntax(format!(
            "byte 0x{b:02X} is not printable ASCII"
        )));
    }
    let Some(rest) = line.strip_prefix(b"$") else {
        return Err(FrameFault::Syntax(
            "a line starts with a dollar sign".into(),
        ));
    };
    let Some(star) = rest.iter().position(|&b| b == b'*') else {
        return Err(FrameFault::Syntax("no asterisk before the checksum".into()));
    };
    let (body, cs) = (&rest[..star], &rest[star + 1..]);
    let sent = match cs {
        [h, l] if is_upper_hex(*h) && is_upper_hex(*l) => hex_value(*h) * 16 + hex_value(*l),
        _ => {
            return Err(FrameFault::Syntax(
                "the checksum is two upper-case hex digits after the asterisk, then the line end"
                    .into(),
            ));
        }
    };
    let computed = checksum(body);
    if sent != computed {
        return Err(FrameFault::Checksum { sent, computed });
    }
    if body.contains(&b'$') {
        return Err(FrameFault::Syntax("a dollar sign inside the line".into()));
    }
    // Printable ASCII was checked above, so the body is valid UTF-8.
    std::str::from_utf8(body).map_err(|_| FrameFault::Syntax("not ASCII".into()))
}

fn is_upper_hex(b: u8) -> bool {
    b.is_ascii_digit() || (b'A'..=b'F').contains(&b)
}

fn hex_value(b: u8) -> u8 {
    match b {
        b'0'..=b'9' => b - b'0',
        _ => b - b'A' + 10,
    }
}

/// Reads one request line (with or without its `\r\n` or `\n`).
///
/// The checks run in this order, and the first that fails names the error: length
/// (`TOOLONG`), characters and framing (`SYNTAX`), checksum (`CHECKSUM`), command
/// (`SYNTAX`), zone (`ZONE`).
pub fn parse_request(line: &[u8]) -> Result<Request, ProtocolError> {
    if line.len() > MAX_LINE_BYTES {
        return Err(ProtocolError::new(
            None,
            ErrorCode::TooLong,
            format!("a line is at most {MAX_LINE_BYTES} bytes"),
        ));
    }
    let body = unframe(strip_line_end(line)).map_err(|f| match f {
        FrameFault::Syntax(text) => ProtocolError::new(None, ErrorCode::Syntax, text),
        FrameFault::Checksum { sent, computed } => ProtocolError::new(
            None,
            ErrorCode::Checksum,
            format!("checksum mismatch: sent {sent:02X}, computed {computed:02X}"),
        ),
    })?;
    let Some((name, zone)) = body.split_once('#') else {
        return Err(ProtocolError::new(
            None,
            ErrorCode::Syntax,
            "a request is <CMD>#<ZONE>",
        ));
    };
    let command = match name {
        "SENDINF" => RequestKind::SendInf,
        "RESEND" => RequestKind::Resend,
        _ => {
            return Err(ProtocolError::new(
                None,
                ErrorCode::Syntax,
                format!("unknown command '{name}' (SENDINF or RESEND)"),
            ));
        }
    };
    match zone {
        "1" => Ok(Request { command, zone: 1 }),
        "2" => Ok(Request { command, zone: 2 }),
        _ => Err(ProtocolError::new(
            None,
            ErrorCode::Zone,
            format!("no zone '{zone}': the zones are 1 and 2"),
        )),
    }
}

/// What the service reports of one part (a peg in zone 1, a hole in zone 2).
#[derive(Clone, Debug, PartialEq)]
pub struct PartInfo {
    /// The class (TYPE: `S` square, `R` radiused square, `C` circle).
    pub class: Class,
    /// Centroid X in the zone frame, mm.
    pub x_mm: f64,
    /// Centroid Y in the zone frame, mm.
    pub y_mm: f64,
    /// Orientation, degrees from zone +X towards +Y; `None` for a circle.
    pub phi_deg: Option<f64>,
    /// The part's height Z, mm.
    pub z_mm: f64,
    /// The class ID of the CFD&POSE vector.
    pub id: u8,
}

/// A number with two decimals, without the sign of a negative zero (`-0.00`).
fn fixed2(v: f64) -> String {
    let s = format!("{v:.2}");
    if s == "-0.00" { "0.00".into() } else { s }
}

/// The reply to a request.
#[derive(Clone, Debug, PartialEq)]
pub enum Reply {
    /// `INF`: the parts found in a zone.
    Inf {
        /// The zone, 1 or 2.
        zone: u8,
        /// The parts, in the recognizer's scan order.
        parts: Vec<PartInfo>,
    },
    /// `ERR`: the request was refused or could not be served.
    Err {
        /// The zone, when the request named a valid one.
        zone: Option<u8>,
        /// The error code.
        code: ErrorCode,
        /// A short explanation for people.
        text: String,
    },
}

/// Why a reply line could not be read (what a client resends for).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ReplyError {
    /// The checksum does not match the body: the line was damaged on the way.
    #[error("reply checksum mismatch: sent {sent:02X}, computed {computed:02X}")]
    Checksum {
        /// The checksum the line carries.
        sent: u8,
        /// The checksum of the body received.
        computed: u8,
    },
    /// The line is not a reply of this protocol.
    #[error("malformed reply: {0}")]
    Malformed(String),
}

/// Error texts go on the wire: keep them to printable ASCII without the framing bytes,
/// and short.
fn clean_text(text: &str) -> String {
    let mut out: String = text
        .chars()
        .map(|c| match c {
            ' '..='~' if c != '$' && c != '*' => c,
            _ => '?',
        })
        .collect();
    if out.len() > MAX_ERROR_TEXT_BYTES {
        out.truncate(MAX_ERROR_TEXT_BYTES - 3);
        out.push_str("...");
    }
    out
}

impl Reply {
    /// An `ERR` reply; the text is cleaned of bytes the line cannot carry.
    pub fn error(zone: Option<u8>, code: ErrorCode, text: &str) -> Reply {
        Reply::Err {
            zone,
            code,
            text: clean_text(text),
        }
    }

    /// The reply as a full line with its checksum and `\r\n`. Numbers have two decimals;
    /// an error text is cleaned as by [`Reply::error`].
    pub fn to_line(&self) -> String {
        let mut body = String::new();
        match self {
            Reply::Inf { zone, parts } => {
                let _ = write!(body, "INF#{zone},{}", parts.len());
                for p in parts {
                    let _ = write!(
                        body,
                        ",{},{},{},{},{},{}",
                        p.class.letter(),
                        fixed2(p.x_mm),
                        fixed2(p.y_mm),
                        p.phi_deg.map_or(String::new(), fixed2),
                        fixed2(p.z_mm),
                        p.id
                    );
                }
            }
            Reply::Err { zone, code, text } => {
                let zone = zone.map_or("-".to_string(), |z| z.to_string());
                let _ = write!(body, "ERR#{zone},{},{}", code.name(), clean_text(text));
            }
        }
        frame(&body)
    }

    /// Reads a reply line (with or without its `\r\n` or `\n`), checksum first.
    pub fn parse(line: &[u8]) -> Result<Reply, ReplyError> {
        if line.len() > MAX_REPLY_BYTES {
            return Err(ReplyError::Malformed(format!(
                "longer than {MAX_REPLY_BYTES} bytes"
            )));
        }
        let body = unframe(strip_line_end(line)).map_err(|f| match f {
            FrameFault::Syntax(text) => ReplyError::Malformed(text),
            FrameFault::Checksum { sent, computed } => ReplyError::Checksum { sent, computed },
        })?;
        let bad = |what: &str| ReplyError::Malformed(what.to_string());
        if let Some(rest) = body.strip_prefix("INF#") {
            let fields: Vec<&str> = rest.split(',').collect();
            let zone = parse_zone(fields[0]).ok_or_else(|| bad("INF zone is not 1 or 2"))?;
            let n: usize = fields
                .get(1)
                .filter(|s| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit()))
                .and_then(|s| s.parse().ok())
                .ok_or_else(|| bad("INF part count is not a number"))?;
            let parts = &fields[2..];
            if parts.len() != n.saturating_mul(6) {
                return Err(ReplyError::Malformed(format!(
                    "INF says {n} parts but carries {} fields (6 a part)",
                    parts.len()
                )));
            }
            let parts = parts
                .chunks(6)
                .map(parse_part)
                .collect::<Result<Vec<_>, _>>()?;
            Ok(Reply::Inf { zone, parts })
        } else if let Some(rest) = body.strip_prefix("ERR#") {
            let mut fields = rest.splitn(3, ',');
            let zone = match fields.next() {
                Some("-") => None,
                Some(z) => Some(parse_zone(z).ok_or_else(|| bad("ERR zone is not 1, 2 or -"))?),
                None => unreachable!("splitn yields at least one field"),
            };
            let code = fields
                .next()
                .and_then(ErrorCode::from_name)
                .ok_or_else(|| bad("ERR code unknown"))?;
            let text = fields.next().ok_or_else(|| bad("ERR has no text field"))?;
            Ok(Reply::Err {
                zone,
                code,
                text: text.to_string(),
            })
        } else {
            Err(bad("neither INF nor ERR"))
        }
    }
}

fn parse_zone(s: &str) -> Option<u8> {
    match s {
        "1" => Some(1),
        "2" => Some(2),
        _ => None,
    }
}

/// A number as the protocol writes it: optional `-`, digits, `.`, two digits.
fn parse_fixed2(s: &str) -> Option<f64> {
    let digits = s.strip_prefix('-').unwrap_or(s);
    let (int, frac) = digits.split_once('.')?;
    let ok = !int.is_empty()
        && int.bytes().all(|b| b.is_ascii_digit())
        && frac.len() == 2
        && frac.bytes().all(|b| b.is_ascii_digit());
    if ok { s.parse().ok() } else { None }
}

fn parse_part(f: &[&str]) -> Result<PartInfo, ReplyError> {
    let bad = |what: String| ReplyError::Malformed(what);
    let class = Class::from_letter(f[0]).ok_or_else(|| bad(format!("unknown TYPE '{}'", f[0])))?;
    let num = |i: usize, name: &str| {
        parse_fixed2(f[i])
            .ok_or_else(|| bad(format!("{name} '{}' is not a 2-decimal number", f[i])))
    };
    let phi_deg = match (class, f[3]) {
        (Class::Circle, "") => None,
        (Class::Circle, _) => return Err(bad("a circle has an empty PHI".into())),
        (_, _) => Some(num(3, "PHI")?),
    };
    let id = f[5]
        .parse::<u8>()
        .ok()
        .filter(|_| f[5].bytes().all(|b| b.is_ascii_digit()))
        .ok_or_else(|| bad(format!("ID '{}' is not a number 0-255", f[5])))?;
    Ok(PartInfo {
        class,
        x_mm: num(1, "X")?,
        y_mm: num(2, "Y")?,
        phi_deg,
        z_mm: num(4, "Z")?,
        id,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The worked examples of the spec (protocol-examples.md), byte for byte.
    #[test]
    fn checksum_examples_of_the_spec() {
        assert_eq!(Request::send_inf(1).to_line(), "$SENDINF#1*4F\r\n");
        assert_eq!(Request::send_inf(2).to_line(), "$SENDINF#2*4C\r\n");
        assert_eq!(Request::resend(1).to_line(), "$RESEND#1*19\r\n");
        assert_eq!(Request::resend(2).to_line(), "$RESEND#2*1A\r\n");
        let inf = Reply::Inf {
            zone: 1,
            parts: vec![PartInfo {
                class: Class::Square,
                x_mm: 62.4,
                y_mm: 144.1,
                phi_deg: Some(10.0),
                z_mm: 40.0,
                id: 2,
            }],
        };
        assert_eq!(
            inf.to_line(),
            "$INF#1,1,S,62.40,144.10,10.00,40.00,2*1A\r\n"
        );
        let err = Reply::error(None, ErrorCode::Checksum, "checksum mismatch");
        assert_eq!(err.to_line(), "$ERR#-,CHECKSUM,checksum mismatch*6F\r\n");
        // ... and accepted as they are, with either line end or none.
        for (line, req) in [
            ("$SENDINF#1*4F", Request::send_inf(1)),
            ("$SENDINF#2*4C", Request::send_inf(2)),
            ("$RESEND#1*19", Request::resend(1)),
            ("$RESEND#2*1A", Request::resend(2)),
        ] {
            for end in ["\r\n", "\n", ""] {
                let l = format!("{line}{end}");
                assert_eq!(parse_request(l.as_bytes()), Ok(req), "{l:?}");
            }
        }
        assert_eq!(
            Reply::parse(b"$INF#1,1,S,62.40,144.10,10.00,40.00,2*1A\r\n"),
            Ok(inf)
        );
        assert_eq!(
            Reply::parse(b"$ERR#-,CHECKSUM,checksum mismatch*6F\r\n"),
            Ok(err)
        );
        assert_eq!(checksum(b"SENDINF#1"), 0x4F);
        assert_eq!(checksum(b""), 0);
    }

    #[test]
    fn request_errors_name_their_code() {
        let code = |l: &[u8]| parse_request(l).unwrap_err().code;
        assert_eq!(code(b"$SENDINF#1*4E\r\n"), ErrorCode::Checksum);
        assert_eq!(code(b"$SENDINF#1*4f\r\n"), ErrorCode::Syntax);
        assert_eq!(code(b"SENDINF#1*4F\r\n"), ErrorCode::Syntax);
        assert_eq!(code(b"$SENDINF#1\r\n"), ErrorCode::Syntax);
        assert_eq!(code(b"$SENDINF#1*4F \r\n"), ErrorCode::Syntax);
        assert_eq!(code(b"\r\n"), ErrorCode::Syntax);
        assert_eq!(code(b"$SENDINF#1*4F\r\r\n"), ErrorCode::Syntax);
        assert_eq!(code(b"$\xff*FF\r\n"), ErrorCode::Syntax);
        let frame = |b: &str| format!("${b}*{:02X}\r\n", checksum(b.as_bytes()));
        assert_eq!(code(frame("SENDINF#3").as_bytes()), ErrorCode::Zone);
        assert_eq!(code(frame("SENDINF#").as_bytes()), ErrorCode::Zone);
        assert_eq!(code(frame("SENDINF#01").as_bytes()), ErrorCode::Zone);
        assert_eq!(code(frame("SENDINF1").as_bytes()), ErrorCode::Syntax);
        assert_eq!(code(frame("sendinf#1").as_bytes()), ErrorCode::Syntax);
        assert_eq!(code(frame("SEND$INF#1").as_bytes()), ErrorCode::Syntax);
        let long = vec![b'A'; MAX_LINE_BYTES + 1];
        assert_eq!(code(&long), ErrorCode::TooLong);
        // At the limit, the line is read (and found not to be a request).
        assert_eq!(code(&long[..MAX_LINE_BYTES]), ErrorCode::Syntax);
    }

    #[test]
    fn replies_round_trip_and_check_their_checksum() {
        let inf = Reply::Inf {
            zone: 2,
            parts: vec![
                PartInfo {
                    class: Class::Circle,
                    x_mm: -0.001,
                    y_mm: 12.345,
                    phi_deg: None,
                    z_mm: 25.0,
                    id: 1,
                },
                PartInfo {
                    class: Class::RadiusedSquare,
                    x_mm: 105.0,
                    y_mm: -45.5,
                    phi_deg: Some(359.99),
                    z_mm: 25.0,
                    id: 3,
                },
            ],
        };
        let line = inf.to_line();
        assert!(line.starts_with("$INF#2,2,C,0.00,12.35,,25.00,1,R,105.00,-45.50,359.99,"));
        let back = Reply::parse(line.as_bytes()).unwrap();
        assert_eq!(back.to_line(), line);
        let mut damaged = line.clone().into_bytes();
        damaged[10] = b'9';
        assert!(matches!(
            Reply::parse(&damaged),
            Err(ReplyError::Checksum { .. })
        ));
        let empty = Reply::Inf {
            zone: 1,
            parts: vec![],
        };
        assert_eq!(Reply::parse(empty.to_line().as_bytes()), Ok(empty));
    }

    #[test]
    fn error_texts_cannot_break_the_framing() {
        let r = Reply::error(Some(1), ErrorCode::Vision, "a*b$c\r\nd é");
        let line = r.to_line();
        assert_eq!(line.matches('$').count(), 1);
        assert_eq!(line.matches('*').count(), 1);
        assert!(line.ends_with("\r\n") && line.is_ascii());
        assert_eq!(Reply::parse(line.as_bytes()), Ok(r));
        let long = Reply::error(None, ErrorCode::Vision, &"x".repeat(1000));
        assert!(long.to_line().len() < 200);
    }
}
