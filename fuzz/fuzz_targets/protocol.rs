//! The request parser of the vision service and the reply parser of its client, fed the
//! same line: both read `$body*CS` framing, so one corpus of lines serves both.

use twin::cell::protocol::{MAX_ERROR_TEXT_BYTES, Reply, parse_request};

fn main() {
    afl::fuzz!(|data: &[u8]| {
        if let Ok(req) = parse_request(data) {
            let again = parse_request(req.to_line().as_bytes());
            assert_eq!(again, Ok(req), "a request does not survive to_line");
        }
        if let Ok(reply) = Reply::parse(data) {
            // to_line cuts longer error texts on purpose, so only shorter ones come back.
            let cut =
                matches!(&reply, Reply::Err { text, .. } if text.len() > MAX_ERROR_TEXT_BYTES);
            let again = Reply::parse(reply.to_line().as_bytes());
            if cut {
                assert!(again.is_ok(), "a cut reply does not parse: {again:?}");
            } else {
                assert_eq!(again, Ok(reply), "a reply does not survive to_line");
            }
        }
    });
}
