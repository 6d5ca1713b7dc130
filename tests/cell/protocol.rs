//! The vision protocol in-process: the wire format against a second checksum written here,
//! the service on the example frames against their drawn truth, its error replies, the
//! frames folder, and the client's resend rules under injected faults. The same over TCP
//! against the real `twin serve` is in `protocol_tcp`.

use crate::util::scratch;
use crate::util::serve::{assert_parts_match_truth, example_frames, framed, truth, well_framed};
use image::GrayImage;
use proptest::prelude::*;
use std::io;
use std::sync::Arc;
use twin::cell::FrameSource;
use twin::cell::calibration::{calibrations_for, unknown_cell_calibration, zone_calibration};
use twin::cell::client::{Client, ClientError, InProcess, Transport};
use twin::cell::frames::FileFrames;
use twin::cell::protocol::{
    self, ErrorCode, PartInfo, Reply, Request, RequestKind, checksum, parse_request,
};
use twin::cell::service::VisionService;
use twin::scene::Scene;
use twin::shape::Class;
use twin::vision::{self, Polarity};

const VALID: [&str; 4] = ["SENDINF#1", "SENDINF#2", "RESEND#1", "RESEND#2"];

fn prototype() -> Arc<dyn vision::Classifier + Send + Sync> {
    Arc::new(vision::PrototypeClassifier::new())
}

fn service<S: FrameSource>(source: S) -> VisionService<S> {
    VisionService::new(source, calibrations_for(None).unwrap(), prototype())
}

/// A camera made of frames in memory (or of failures), cycling per zone.
struct Frames {
    zone1: Vec<Result<GrayImage, String>>,
    zone2: Vec<Result<GrayImage, String>>,
    taken: [usize; 2],
}

impl Frames {
    fn new(zone1: Vec<Result<GrayImage, String>>, zone2: Vec<Result<GrayImage, String>>) -> Self {
        Frames {
            zone1,
            zone2,
            taken: [0, 0],
        }
    }
}

impl FrameSource for Frames {
    fn acquire(&mut self, zone: u8) -> Result<GrayImage, twin::cell::CameraError> {
        let i = usize::from(zone - 1);
        let list = if zone == 1 { &self.zone1 } else { &self.zone2 };
        let item = list[self.taken[i] % list.len()].clone();
        self.taken[i] += 1;
        match item {
            Ok(img) => Ok(img),
            Err(msg) if msg == "panic" => panic!("the camera fell over"),
            Err(msg) => Err(twin::cell::CameraError::Device(msg)),
        }
    }
}

fn asset(name: &str) -> GrayImage {
    twin::io::frame::load(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("assets")
            .join(name),
    )
    .unwrap()
}

fn parts_of(reply: &[u8]) -> Vec<PartInfo> {
    match Reply::parse(reply) {
        Ok(Reply::Inf { parts, .. }) => parts,
        other => panic!(
            "not an INF: {other:?} from {:?}",
            String::from_utf8_lossy(reply)
        ),
    }
}

fn err_code(reply: &[u8]) -> ErrorCode {
    match Reply::parse(reply) {
        Ok(Reply::Err { code, .. }) => code,
        other => panic!(
            "not an ERR: {other:?} from {:?}",
            String::from_utf8_lossy(reply)
        ),
    }
}

#[test]
fn the_library_checksum_agrees_with_a_second_one() {
    for body in VALID {
        assert_eq!(
            Request::to_line(&parse_request(&framed(body)).unwrap()).as_bytes(),
            framed(body)
        );
    }
    let long =
        "INF#2,3,S,105.00,45.00,7.97,0.00,2,C,40.00,45.00,,0.00,1,R,70.01,99.99,95.93,0.00,3";
    assert_eq!(
        Reply::parse(&framed(long)).unwrap().to_line().as_bytes(),
        framed(long)
    );
    assert!(well_framed(framed(long).as_slice()));
    assert_eq!(
        format!("{:02X}", checksum(long.as_bytes())).as_bytes(),
        &framed(long)[long.len() + 2..long.len() + 4]
    );
}

fn request_body() -> impl Strategy<Value = String> {
    prop_oneof![
        // The valid bodies, then single-byte edits of them.
        (0usize..4).prop_map(|i| VALID[i].to_string()),
        ((0usize..4), any::<prop::sample::Index>(), 0x20u8..0x7f).prop_map(|(i, at, b)| {
            let mut s = VALID[i].as_bytes().to_vec();
            let k = at.index(s.len());
            s[k] = b;
            String::from_utf8(s).unwrap()
        }),
        "[A-Z#0-9]{0,12}",
        "[ -~]{0,40}",
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    /// With a right checksum, exactly the four requests of the protocol are accepted.
    #[test]
    fn only_the_four_requests_parse(body in request_body()) {
        let line = framed(&body);
        let parsed = parse_request(&line);
        let valid = VALID.contains(&body.as_str());
        prop_assert_eq!(parsed.is_ok(), valid, "{:?}: {:?}", body, parsed);
        if let Ok(r) = parsed {
            prop_assert_eq!(r.to_line().into_bytes(), line);
        }
    }

    /// Any reply survives its line: written, read back and written again, byte for byte.
    #[test]
    fn replies_round_trip(
        zone in 1u8..=2,
        parts in prop::collection::vec(
            (0usize..3, -5000.0f64..5000.0, -5000.0f64..5000.0, 0.0f64..360.0, 0.0f64..100.0),
            0..8,
        ),
        err in prop::option::of((0usize..7, "[ -~]{0,60}", any::<bool>())),
    ) {
        let reply = match err {
            Some((code, text, with_zone)) => Reply::error(
                with_zone.then_some(zone),
                ErrorCode::ALL[code],
                &text,
            ),
            None => Reply::Inf {
                zone,
                parts: parts
                    .iter()
                    .map(|&(c, x, y, phi, z)| {
                        let class = Class::ALL[c];
                        PartInfo {
                            class,
                            x_mm: x,
                            y_mm: y,
                            phi_deg: (class != Class::Circle).then_some(phi),
                            z_mm: z,
                            id: class.id(),
                        }
                    })
                    .collect(),
            },
        };
        let line = reply.to_line();
        prop_assert!(well_framed(line.as_bytes()), "{:?}", line);
        let back = Reply::parse(line.as_bytes()).unwrap();
        prop_assert_eq!(back.to_line(), line.clone());
        if let (Reply::Inf { parts: a, .. }, Reply::Inf { parts: b, .. }) = (&reply, &back) {
            for (a, b) in a.iter().zip(b) {
                prop_assert!((a.x_mm - b.x_mm).abs() <= 0.005 + 1e-9);
                prop_assert!((a.y_mm - b.y_mm).abs() <= 0.005 + 1e-9);
            }
        }
        // One damaged byte of the body is always caught (a XOR checksum catches every
        // single-byte error).
        let mut damaged = line.clone().into_bytes();
        let k = 1 + (line.len() * 7 / 13) % (line.len() - 6);
        damaged[k] ^= 0x04;
        prop_assert!(Reply::parse(&damaged).is_err());
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// Any bytes get exactly one framed reply line; only a request gets anything but ERR.
    #[test]
    fn any_bytes_get_one_framed_reply(
        bytes in prop_oneof![
            prop::collection::vec(any::<u8>(), 0..400),
            request_body().prop_map(|b| framed(&b)),
            (request_body(), prop::collection::vec(any::<u8>(), 0..4))
                .prop_map(|(b, tail)| [framed(&b), tail].concat()),
        ]
    ) {
        let mut svc = service(Frames::new(
            vec![Ok(asset("zone1_nominal.png"))],
            vec![Ok(asset("zone2_blocks.png"))],
        ));
        let reply = svc.handle_line(&bytes);
        prop_assert!(well_framed(&reply), "{:?} -> {:?}", bytes, String::from_utf8_lossy(&reply));
        prop_assert_eq!(reply.iter().filter(|&&b| b == b'\n').count(), 1);
        let parsed = Reply::parse(&reply).unwrap();
        let is_request = parse_request(&bytes).is_ok();
        let is_sendinf = matches!(parse_request(&bytes), Ok(r) if r.command == RequestKind::SendInf);
        prop_assert_eq!(matches!(parsed, Reply::Inf { .. }), is_sendinf);
        if !is_request {
            prop_assert!(matches!(parsed, Reply::Err { .. }), "{:?}", parsed);
        }
    }
}

#[test]
fn the_service_reports_the_drawn_parts_of_the_example_frames() {
    let dir = example_frames(
        "protocol_examples",
        &[
            "zone1_nominal.png",
            "zone1_dim_turned.png",
            "zone1_bright_cut.png",
            "zone2_blocks.png",
        ],
    );
    let mut svc = service(FileFrames::open(&dir).unwrap());
    // Name order, then from the first again.
    for stem in [
        "zone1_bright_cut",
        "zone1_dim_turned",
        "zone1_nominal",
        "zone1_bright_cut",
    ] {
        let reply = svc.handle_line(b"$SENDINF#1*4F\r\n");
        assert_parts_match_truth(&parts_of(&reply), &truth(stem), 0.0, stem);
        let rec = svc
            .last_recognition(1)
            .expect("a recognition after SENDINF");
        assert_eq!(
            rec.pieces.len(),
            truth(stem)["pieces"].as_array().unwrap().len()
        );
    }
    let reply = svc.handle_line(b"$SENDINF#2*4C\r\n");
    assert_parts_match_truth(&parts_of(&reply), &truth("zone2_blocks"), 0.0, "zone 2");
    assert!(svc.last_recognition(3).is_none() && svc.last_recognition(0).is_none());
}

#[test]
fn resend_repeats_the_last_reply_of_its_zone_byte_for_byte() {
    let mut svc = service(Frames::new(
        vec![
            Ok(asset("zone1_nominal.png")),
            Ok(asset("zone1_dim_turned.png")),
        ],
        vec![Ok(asset("zone2_blocks.png"))],
    ));
    assert_eq!(
        err_code(&svc.handle_line(b"$RESEND#1*19\r\n")),
        ErrorCode::NoData
    );
    let first = svc.handle_line(b"$SENDINF#1*4F\r\n");
    assert_eq!(svc.handle_line(b"$RESEND#1*19\r\n"), first);
    let second = svc.handle_line(b"$SENDINF#1*4F\r\n");
    assert_ne!(first, second, "two frames, two replies");
    assert_eq!(
        err_code(&svc.handle_line(b"$RESEND#1\r\n")),
        ErrorCode::Syntax
    );
    assert_eq!(
        svc.handle_line(b"$RESEND#1*19\n"),
        second,
        "bare \\n accepted"
    );
    assert_eq!(
        svc.handle_line(b"$RESEND#1*19"),
        second,
        "no line end accepted"
    );
    // Zone 2 has its own memory.
    assert_eq!(
        err_code(&svc.handle_line(b"$RESEND#2*1A\r\n")),
        ErrorCode::NoData
    );
    // Errors of bad requests are not remembered.
    svc.handle_line(b"$SENDINF#1*00\r\n");
    assert_eq!(svc.handle_line(b"$RESEND#1*19\r\n"), second);
}

#[test]
fn frames_without_leds_or_parts_and_camera_faults_are_vision_errors() {
    let (no_parts, _) = twin::synthetic::draw(&twin::synthetic::FrameSpec::default());
    let (no_leds, _) = twin::synthetic::draw(&twin::synthetic::FrameSpec {
        draw_leds: false,
        ..crate::util::three_part_frame(
            30.0,
            0.0,
            crate::util::Conditions {
                gain: 1.0,
                scale_px_per_mm: 3.2,
                led_line_deg: 0.0,
                seed: 3,
            },
        )
    });
    let mut svc = service(Frames::new(
        vec![
            Ok(no_parts),
            Ok(no_leds),
            Err("lens cap on".into()),
            Err("panic".into()),
            Ok(asset("zone1_nominal.png")),
        ],
        vec![Ok(GrayImage::new(640, 480))],
    ));
    let text = |reply: &[u8]| match Reply::parse(reply).unwrap() {
        Reply::Err {
            zone: Some(1),
            code: ErrorCode::Vision,
            text,
        } => text,
        other => panic!("{other:?}"),
    };
    assert!(text(&svc.handle_line(b"$SENDINF#1*4F\r\n")).contains("no part"));
    assert!(svc.last_recognition(1).is_some(), "a frame was recognised");
    let no_frame = svc.handle_line(b"$SENDINF#1*4F\r\n");
    assert!(text(&no_frame).contains("no zone frame"), "{no_frame:?}");
    // RESEND repeats a VISION error too: it was the last reply of the zone.
    assert_eq!(svc.handle_line(b"$RESEND#1*19\r\n"), no_frame);
    assert!(text(&svc.handle_line(b"$SENDINF#1*4F\r\n")).contains("lens cap on"));
    assert!(
        svc.last_recognition(1).is_none(),
        "no frame, no recognition"
    );
    assert!(text(&svc.handle_line(b"$SENDINF#1*4F\r\n")).contains("camera fell over"));
    // The service goes on after a panicking camera.
    assert_parts_match_truth(
        &parts_of(&svc.handle_line(b"$SENDINF#1*4F\r\n")),
        &truth("zone1_nominal"),
        0.0,
        "after the faults",
    );
    let blank = svc.handle_line(b"$SENDINF#2*4C\r\n");
    assert_eq!(err_code(&blank), ErrorCode::Vision);
}

#[test]
fn the_frames_folder_is_listed_in_name_order_and_bad_files_are_named() {
    let dir = example_frames(
        "protocol_frames_folder",
        &["zone1_nominal.png", "zone2_blocks.png"],
    );
    std::fs::write(
        dir.join("zone1_a_broken.png"),
        b"\x89PNG\r\n\x1a\nnot really",
    )
    .unwrap();
    std::fs::write(dir.join("zone1_z.PGM"), b"P5\n64 64\n255\n").unwrap();
    for ignored in ["zone3.png", "notes.txt", "zone1.json", "azone1.png"] {
        std::fs::write(dir.join(ignored), b"x").unwrap();
    }
    let frames = FileFrames::open(&dir).unwrap();
    let names: Vec<String> = frames
        .files(1)
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        ["zone1_a_broken.png", "zone1_nominal.png", "zone1_z.PGM"]
    );
    assert_eq!(frames.files(2).len(), 1);
    let mut svc = service(frames);
    let broken = Reply::parse(&svc.handle_line(b"$SENDINF#1*4F\r\n")).unwrap();
    match broken {
        Reply::Err {
            code: ErrorCode::Vision,
            text,
            ..
        } => assert!(
            text.contains("zone1_a_broken.png") && text.contains("decode"),
            "{text}"
        ),
        other => panic!("{other:?}"),
    }
    assert_parts_match_truth(
        &parts_of(&svc.handle_line(b"$SENDINF#1*4F\r\n")),
        &truth("zone1_nominal"),
        0.0,
        "after a broken file",
    );
    let truncated = svc.handle_line(b"$SENDINF#1*4F\r\n");
    assert_eq!(err_code(&truncated), ErrorCode::Vision);
    assert!(String::from_utf8_lossy(&truncated).contains("zone1_z.PGM"));

    let empty = scratch("protocol_frames_empty");
    let e = FileFrames::open(&empty).err().unwrap().to_string();
    assert!(
        e.contains("no frames") && e.contains("protocol_frames_empty"),
        "{e}"
    );
    let missing = empty.join("nowhere");
    let e = format!("{:#}", FileFrames::open(&missing).err().unwrap());
    assert!(e.contains("nowhere") && e.contains("cannot read"), "{e}");

    // A folder with zone 1 only: zone 2 is a VISION error, not a failure to start.
    let only1 = example_frames("protocol_frames_zone1_only", &["zone1_nominal.png"]);
    let mut svc = service(FileFrames::open(&only1).unwrap());
    assert_eq!(
        err_code(&svc.handle_line(b"$SENDINF#2*4C\r\n")),
        ErrorCode::Vision
    );
}

#[test]
fn calibration_follows_the_scene() {
    let scene = Scene::default();
    let c1 = zone_calibration(&scene, 1).unwrap();
    let c2 = zone_calibration(&scene, 2).unwrap();
    assert_eq!(c1.part_height_mm, scene.pegs.length_mm.0);
    assert_eq!(c2.part_height_mm, scene.block_geometry.height_mm.0);
    assert_eq!(
        (c1.polarity, c2.polarity),
        (Polarity::BrightPieces, Polarity::DarkHoles)
    );
    let cam = c1.camera.expect("the scene's camera");
    assert_eq!(cam.focal_px, scene.camera.focal_px.0);
    let ortho = unknown_cell_calibration(2);
    assert_eq!((ortho.camera, ortho.part_height_mm), (None, 0.0));
    assert_eq!(ortho.polarity, Polarity::DarkHoles);
}

/// What a fault-injecting transport does to one exchange.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Fault {
    None,
    /// The reply comes back with one byte changed.
    CorruptReply,
    /// The request reaches the service but its reply is lost (a timeout).
    LoseReply,
    /// The request never reaches the service; the client waits in vain (a timeout).
    LoseRequest,
    /// The request reaches the service with one byte changed.
    CorruptRequest,
    /// The request cannot be written (a broken connection).
    WriteFails,
}

/// The in-process service behind scripted faults; it records every request line.
struct Faulty<'a, S: FrameSource> {
    inner: InProcess<'a, S>,
    faults: Vec<Fault>,
    sent: Vec<String>,
}

impl<S: FrameSource> Transport for Faulty<'_, S> {
    fn exchange(&mut self, line: &[u8]) -> io::Result<Vec<u8>> {
        let fault = self
            .faults
            .get(self.sent.len())
            .copied()
            .unwrap_or(Fault::None);
        self.sent
            .push(String::from_utf8_lossy(line).trim_end().to_string());
        let timed_out = || io::Error::new(io::ErrorKind::TimedOut, "no reply in time");
        match fault {
            Fault::None => self.inner.exchange(line),
            Fault::CorruptReply => {
                let mut reply = self.inner.exchange(line)?;
                reply[8] = if reply[8] == b'7' { b'8' } else { b'7' };
                Ok(reply)
            }
            Fault::LoseReply => {
                self.inner.exchange(line)?;
                Err(timed_out())
            }
            Fault::LoseRequest => Err(timed_out()),
            Fault::CorruptRequest => {
                let mut l = line.to_vec();
                l[1] = b'X';
                self.inner.exchange(&l)
            }
            Fault::WriteFails => Err(io::Error::new(io::ErrorKind::BrokenPipe, "broken pipe")),
        }
    }
}

fn nominal_service() -> VisionService<Frames> {
    service(Frames::new(
        vec![Ok(asset("zone1_nominal.png"))],
        vec![Ok(asset("zone2_blocks.png"))],
    ))
}

/// Runs one `send_inf(1)` through `faults`; the requests sent, resends, and the result.
fn through(
    faults: &[Fault],
    max_retries: u32,
) -> (Vec<String>, u64, Result<Vec<PartInfo>, ClientError>) {
    let mut svc = nominal_service();
    let mut client = Client::new(Faulty {
        inner: InProcess(&mut svc),
        faults: faults.to_vec(),
        sent: Vec::new(),
    })
    .with_max_retries(max_retries);
    let result = client.send_inf(1);
    let resends = client.resends();
    (
        std::mem::take(&mut client.transport_mut().sent),
        resends,
        result,
    )
}

#[test]
fn the_client_resends_by_its_rules() {
    let clean = through(&[], 3).2.unwrap();
    assert_parts_match_truth(&clean, &truth("zone1_nominal"), 0.0, "clean");
    let (s, r) = ("$SENDINF#1*4F", "$RESEND#1*19");
    for (faults, expected) in [
        (vec![], vec![s]),
        (vec![Fault::CorruptReply], vec![s, r]),
        (vec![Fault::LoseReply], vec![s, r]),
        (
            vec![Fault::CorruptReply, Fault::CorruptReply],
            vec![s, r, r],
        ),
        // Lost before any SENDINF was served: RESEND finds nothing, so SENDINF again.
        (vec![Fault::LoseRequest], vec![s, r, s]),
        (vec![Fault::CorruptRequest], vec![s, s]),
        (vec![Fault::WriteFails], vec![s, s]),
        (vec![Fault::LoseReply, Fault::CorruptRequest], vec![s, r, r]),
    ] {
        let (sent, resends, result) = through(&faults, 3);
        assert_eq!(sent, expected, "{faults:?}");
        assert_eq!(resends, expected.len() as u64 - 1, "{faults:?}");
        assert_eq!(result.unwrap(), clean, "{faults:?}");
    }
}

#[test]
fn the_client_gives_up_after_its_retries_and_does_not_retry_vision_errors() {
    let (sent, resends, result) = through(&[Fault::CorruptReply; 10], 2);
    assert_eq!(sent.len(), 3);
    assert_eq!(resends, 2);
    match result {
        Err(ClientError::GaveUp { attempts: 3, last }) => {
            assert!(last.contains("checksum"), "{last}")
        }
        other => panic!("{other:?}"),
    }
    let mut svc = service(Frames::new(
        vec![Ok(GrayImage::new(640, 480))],
        vec![Ok(GrayImage::new(640, 480))],
    ));
    let mut client = Client::new(InProcess(&mut svc));
    match client.send_inf(2) {
        Err(ClientError::Vision { zone: 2, text }) => assert!(text.contains("no zone frame")),
        other => panic!("{other:?}"),
    }
    assert_eq!(client.resends(), 0);
    assert!(matches!(client.send_inf(3), Err(ClientError::BadZone(3))));
    assert!(matches!(client.send_inf(0), Err(ClientError::BadZone(0))));
}

#[test]
fn every_error_code_has_its_wire_name() {
    let names: Vec<&str> = ErrorCode::ALL.iter().map(|c| c.name()).collect();
    assert_eq!(
        names,
        [
            "CHECKSUM", "SYNTAX", "ZONE", "TOOLONG", "NODATA", "VISION", "BUSY"
        ]
    );
    for c in ErrorCode::ALL {
        assert_eq!(ErrorCode::from_name(c.name()), Some(c));
    }
    assert_eq!(protocol::MAX_LINE_BYTES, 256);
}
