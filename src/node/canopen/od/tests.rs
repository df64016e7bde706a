use super::*;
use crate::node::canopen::emcy::Emcy;
use crate::node::canopen::sdo::SdoServer;

fn tcu() -> Common {
    Common {
        role: RoleId::Tcu(3),
        node: 34,
        name: Value::of(b"emu-brake TCU03").unwrap(),
        errors: Errors::default(),
        heartbeat_ms: 100,
        revision: 1,
        params: NodeParams::default(),
        retimed: false,
        own: crate::node::canopen::own::Own::None,
    }
}

#[test]
fn every_entry_of_the_table_reads_and_what_is_not_in_it_does_not() {
    let mut od = tcu();
    od.errors.record(Emcy {
        code: 0x5000,
        bit: 1,
    });
    for e in ENTRIES {
        let v = od.read(e.index, e.sub);
        if e.index == 0x1003 && e.sub > 1 {
            assert_eq!(v, Err(Abort::NoSubIndex), "an empty history entry");
            continue;
        }
        let v = v.unwrap_or_else(|a| panic!("{:04X}.{}: {a:?}", e.index, e.sub));
        let want = match e.ty {
            DataType::Unsigned8 => Some(1),
            DataType::Unsigned16 => Some(2),
            DataType::Unsigned32 => Some(4),
            DataType::VisibleString => None,
            other => Some(other.bytes()),
        };
        if let Some(n) = want {
            assert_eq!(v.as_slice().len(), n, "{:04X}.{}", e.index, e.sub);
        }
    }
    assert_eq!(od.read(0x1018, 4).unwrap().as_slice(), [34, 0, 0, 0]);
    assert_eq!(od.read(0x2000, 0), Err(Abort::NoObject));
    assert_eq!(od.read(0x1018, 9), Err(Abort::NoSubIndex));
}

#[test]
fn through_the_sdo_server_identity_reads_and_the_heartbeat_time_writes_in_pre_operational() {
    let (mut s, mut od) = (SdoServer::default(), tcu());
    let up = |s: &mut SdoServer, od: &mut Common, sub: u8| {
        s.on_request(&[0x40, 0x18, 0x10, sub, 0, 0, 0, 0], od, State::Operational)
    };
    assert_eq!(
        up(&mut s, &mut od, 2),
        Some([0x43, 0x18, 0x10, 2, 5, 0, 0, 0])
    );
    let write = [0x2B, 0x17, 0x10, 0, 0xF4, 0x01, 0, 0];
    let r = s.on_request(&write, &mut od, State::Operational).unwrap();
    assert_eq!(r[0], 0x80, "refused in operational");
    let r = s
        .on_request(&write, &mut od, State::PreOperational)
        .unwrap();
    assert_eq!(r[0], 0x60);
    assert_eq!(od.heartbeat_ms, 500);
    let r = s.on_request(
        &[0x2F, 0x18, 0x10, 4, 9, 0, 0, 0],
        &mut od,
        State::PreOperational,
    );
    assert_eq!(
        r.map(|r| r[4..8].to_vec()),
        Some(Abort::WriteOfReadOnly.code().to_le_bytes().to_vec())
    );
}
