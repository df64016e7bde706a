use super::*;

/// 0x1008: the device name (read-only, 11 bytes: segmented); 0x1001: the error register (one
/// byte); 0x2000: a parameter (u16, written in pre-operational only, at most 500).
struct Od {
    param: u16,
}

impl Dictionary for Od {
    fn read(&self, index: u16, sub: u8) -> Result<Value, Abort> {
        let v = match (index, sub) {
            (0x1008, 0) => Value::of(b"emu-brake 1"),
            (0x1001, 0) => Value::of(&[0x01]),
            (0x2000, 0) => Value::of(&self.param.to_le_bytes()),
            (0x1008 | 0x1001 | 0x2000, _) => return Err(Abort::NoSubIndex),
            _ => return Err(Abort::NoObject),
        };
        v.ok_or(Abort::LengthMismatch)
    }

    fn write(&mut self, index: u16, sub: u8, data: &[u8], state: State) -> Result<(), Abort> {
        match (index, sub) {
            (0x2000, 0) => {
                if state != State::PreOperational {
                    return Err(Abort::DeviceState);
                }
                let [a, b] = <[u8; 2]>::try_from(data).map_err(|_| Abort::LengthMismatch)?;
                let v = u16::from_le_bytes([a, b]);
                if v > 500 {
                    return Err(Abort::ValueRange);
                }
                self.param = v;
                Ok(())
            }
            (0x1008 | 0x1001, 0) => Err(Abort::WriteOfReadOnly),
            _ => Err(Abort::NoObject),
        }
    }
}

fn req(cs: u8, index: u16, sub: u8, data: [u8; 4]) -> [u8; 8] {
    let i = index.to_le_bytes();
    [cs, i[0], i[1], sub, data[0], data[1], data[2], data[3]]
}

fn aborted(r: Option<[u8; 8]>, a: Abort) {
    let r = r.expect("a response");
    assert_eq!(r[0], 0x80, "{r:02x?}");
    assert_eq!(
        u32::from_le_bytes([r[4], r[5], r[6], r[7]]),
        a.code(),
        "{r:02x?}"
    );
}

#[test]
fn an_expedited_upload_gives_the_value_and_its_size() {
    let (mut s, mut od) = (SdoServer::default(), Od { param: 300 });
    let r = s.on_request(&req(0x40, 0x2000, 0, [0; 4]), &mut od, State::Operational);
    // Expedited, size indicated, 2 bytes without data: 0x4B.
    assert_eq!(r, Some([0x4B, 0x00, 0x20, 0x00, 0x2C, 0x01, 0x00, 0x00]));
    let r = s.on_request(
        &req(0x40, 0x1001, 0, [0; 4]),
        &mut od,
        State::PreOperational,
    );
    assert_eq!(r, Some([0x4F, 0x01, 0x10, 0x00, 0x01, 0, 0, 0]));
    assert!(!s.busy());
}

#[test]
fn a_segmented_upload_gives_seven_bytes_a_segment_with_the_toggle() {
    let (mut s, mut od) = (SdoServer::default(), Od { param: 0 });
    let st = State::PreOperational;
    let r = s
        .on_request(&req(0x40, 0x1008, 0, [0; 4]), &mut od, st)
        .unwrap();
    assert_eq!(
        r,
        [0x41, 0x08, 0x10, 0x00, 11, 0, 0, 0],
        "segmented, 11 bytes"
    );
    let r = s
        .on_request(&[0x60, 0, 0, 0, 0, 0, 0, 0], &mut od, st)
        .unwrap();
    assert_eq!(r, [0x00, b'e', b'm', b'u', b'-', b'b', b'r', b'a']);
    // The last segment: toggle 1, 3 bytes without data, c set.
    let r = s
        .on_request(&[0x70, 0, 0, 0, 0, 0, 0, 0], &mut od, st)
        .unwrap();
    assert_eq!(r, [0x10 | (3 << 1) | 1, b'k', b'e', b' ', b'1', 0, 0, 0]);
    assert!(!s.busy());
    // A toggle that did not alternate aborts.
    s.on_request(&req(0x40, 0x1008, 0, [0; 4]), &mut od, st);
    aborted(
        s.on_request(&[0x70, 0, 0, 0, 0, 0, 0, 0], &mut od, st),
        Abort::ToggleNotAlternated,
    );
    assert!(!s.busy());
}

#[test]
fn a_parameter_is_written_in_pre_operational_only_and_checked() {
    let (mut s, mut od) = (SdoServer::default(), Od { param: 0 });
    // Expedited, size indicated, 2 bytes without data: 0x2B; 400 = 0x0190.
    let write = |v: u16| {
        let b = v.to_le_bytes();
        req(0x2B, 0x2000, 0, [b[0], b[1], 0, 0])
    };
    let r = s.on_request(&write(400), &mut od, State::PreOperational);
    assert_eq!(r, Some([0x60, 0x00, 0x20, 0x00, 0, 0, 0, 0]));
    assert_eq!(od.param, 400);
    aborted(
        s.on_request(&write(200), &mut od, State::Operational),
        Abort::DeviceState,
    );
    aborted(
        s.on_request(&write(900), &mut od, State::PreOperational),
        Abort::ValueRange,
    );
    aborted(
        s.on_request(
            &req(0x2F, 0x2000, 0, [1, 0, 0, 0]),
            &mut od,
            State::PreOperational,
        ),
        Abort::LengthMismatch,
    );
    aborted(
        s.on_request(
            &req(0x2F, 0x1001, 0, [1, 0, 0, 0]),
            &mut od,
            State::PreOperational,
        ),
        Abort::WriteOfReadOnly,
    );
    assert_eq!(od.param, 400, "a refused write changes nothing");
}

#[test]
fn a_segmented_download_is_written_at_its_last_segment() {
    let (mut s, mut od) = (SdoServer::default(), Od { param: 0 });
    let st = State::PreOperational;
    // Segmented, size indicated: 2 bytes.
    let r = s.on_request(&req(0x21, 0x2000, 0, [2, 0, 0, 0]), &mut od, st);
    assert_eq!(r, Some([0x60, 0x00, 0x20, 0x00, 0, 0, 0, 0]));
    assert!(s.busy());
    // The one segment: toggle 0, 5 bytes without data, last; 0x00FA = 250.
    let r = s.on_request(&[(5 << 1) | 1, 0xFA, 0x00, 0, 0, 0, 0, 0], &mut od, st);
    assert_eq!(r, Some([0x20, 0, 0, 0, 0, 0, 0, 0]));
    assert_eq!(od.param, 250);
    // A size that the segments do not make aborts, and writes nothing.
    s.on_request(&req(0x21, 0x2000, 0, [3, 0, 0, 0]), &mut od, st);
    aborted(
        s.on_request(&[(5 << 1) | 1, 0x10, 0x00, 0, 0, 0, 0, 0], &mut od, st),
        Abort::LengthMismatch,
    );
    assert_eq!(od.param, 250);
}

#[test]
fn unknown_objects_specifiers_and_a_clients_abort() {
    let (mut s, mut od) = (SdoServer::default(), Od { param: 0 });
    let st = State::PreOperational;
    aborted(
        s.on_request(&req(0x40, 0x3000, 0, [0; 4]), &mut od, st),
        Abort::NoObject,
    );
    aborted(
        s.on_request(&req(0x40, 0x1008, 1, [0; 4]), &mut od, st),
        Abort::NoSubIndex,
    );
    aborted(
        s.on_request(&req(0xE0, 0x1008, 0, [0; 4]), &mut od, st),
        Abort::CommandUnknown,
    );
    s.on_request(&req(0x40, 0x1008, 0, [0; 4]), &mut od, st);
    assert!(s.busy());
    assert_eq!(
        s.on_request(&req(0x80, 0x1008, 0, [0; 4]), &mut od, st),
        None
    );
    assert!(!s.busy(), "the client's abort ends the transfer");
}
