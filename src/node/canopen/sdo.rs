//! The SDO server (CiA 301 §7.2.4): expedited and segmented upload and download, pure. A
//! client's 8-byte request in, the 8-byte response out, against an object dictionary
//! ([`Dictionary`]) that says what each index holds and who may write it. One transfer at a
//! time, as CiA 301 has it for a server channel; a request that does not fit the transfer under
//! way aborts it, with the abort code that says why.
//!
//! | transfer | a request | response |
//! | --- | --- | --- |
//! | idle | initiate upload | the value (≤ 4 bytes, expedited), or its size (segmented: uploading) |
//! | idle | initiate download, expedited | written, or an abort |
//! | idle | initiate download, segmented | downloading (the size, if given, checked at the end) |
//! | uploading | upload segment, toggle as expected | the next ≤ 7 bytes; idle after the last |
//! | downloading | download segment, toggle as expected | acknowledged; written and idle after the last |
//! | any | a wrong toggle | abort 0x0503_0000, idle |
//! | any | an abort from the client | idle, no response |
//! | any | another command specifier | abort 0x0504_0001, idle |

use super::nmt::State;

/// The longest value an object holds here (the device name, a parameter's text).
pub const MAX_VALUE: usize = 64;

/// CiA 301's SDO abort codes (Table 22), those this server gives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Abort {
    ToggleNotAlternated,
    CommandUnknown,
    UnsupportedAccess,
    ReadOfWriteOnly,
    WriteOfReadOnly,
    NoObject,
    LengthMismatch,
    NoSubIndex,
    ValueRange,
    ValueTooHigh,
    ValueTooLow,
    /// The node's state forbids it (a parameter written outside pre-operational).
    DeviceState,
    /// No data available (a live value before its PDO was first sent).
    NoData,
}

impl Abort {
    pub fn code(self) -> u32 {
        match self {
            Abort::ToggleNotAlternated => 0x0503_0000,
            Abort::CommandUnknown => 0x0504_0001,
            Abort::UnsupportedAccess => 0x0601_0000,
            Abort::ReadOfWriteOnly => 0x0601_0001,
            Abort::WriteOfReadOnly => 0x0601_0002,
            Abort::NoObject => 0x0602_0000,
            Abort::LengthMismatch => 0x0607_0010,
            Abort::NoSubIndex => 0x0609_0011,
            Abort::ValueRange => 0x0609_0030,
            Abort::ValueTooHigh => 0x0609_0031,
            Abort::ValueTooLow => 0x0609_0032,
            Abort::DeviceState => 0x0800_0022,
            Abort::NoData => 0x0800_0024,
        }
    }
}

/// A value read from, or to be written to, the dictionary.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Value {
    bytes: [u8; MAX_VALUE],
    len: usize,
}

impl Default for Value {
    fn default() -> Self {
        Self {
            bytes: [0; MAX_VALUE],
            len: 0,
        }
    }
}

impl Value {
    /// `data` as a value; `None` if it is longer than [`MAX_VALUE`].
    pub fn of(data: &[u8]) -> Option<Self> {
        let mut bytes = [0; MAX_VALUE];
        bytes.get_mut(..data.len())?.copy_from_slice(data);
        Some(Self {
            bytes,
            len: data.len(),
        })
    }

    pub fn as_slice(&self) -> &[u8] {
        self.bytes.get(..self.len).unwrap_or(&[])
    }
}

/// What a node's object dictionary answers.
pub trait Dictionary {
    fn read(&self, index: u16, sub: u8) -> Result<Value, Abort>;
    /// Writes `data`, checked like the parameter file; `state` is the node's NMT state.
    fn write(&mut self, index: u16, sub: u8, data: &[u8], state: State) -> Result<(), Abort>;
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Transfer {
    Idle,
    Uploading {
        at: (u16, u8),
        value: Value,
        sent: usize,
        toggle: u8,
    },
    Downloading {
        at: (u16, u8),
        value: Value,
        size: Option<usize>,
        toggle: u8,
    },
}

/// One SDO server channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SdoServer {
    transfer: Transfer,
}

impl Default for SdoServer {
    fn default() -> Self {
        Self {
            transfer: Transfer::Idle,
        }
    }
}

fn multiplexer(req: &[u8; 8]) -> (u16, u8) {
    (u16::from_le_bytes([req[1], req[2]]), req[3])
}

fn response(cs: u8, (index, sub): (u16, u8), data: [u8; 4]) -> [u8; 8] {
    let i = index.to_le_bytes();
    [cs, i[0], i[1], sub, data[0], data[1], data[2], data[3]]
}

fn abort(at: (u16, u8), a: Abort) -> [u8; 8] {
    response(0x80, at, a.code().to_le_bytes())
}

impl SdoServer {
    /// Whether a transfer is under way.
    pub fn busy(&self) -> bool {
        self.transfer != Transfer::Idle
    }

    /// A client's request; the response, if one is due (a client's abort gets none).
    pub fn on_request(
        &mut self,
        req: &[u8; 8],
        od: &mut dyn Dictionary,
        state: State,
    ) -> Option<[u8; 8]> {
        let transfer = std::mem::replace(&mut self.transfer, Transfer::Idle);
        let at = multiplexer(req);
        let out = match (req[0] >> 5, transfer) {
            (4, _) => return None,
            (2, _) => self.initiate_upload(at, od),
            (1, _) => self.initiate_download(req, at, od, state),
            (3, Transfer::Uploading { .. }) => self.upload_segment(req[0], transfer),
            (0, Transfer::Downloading { .. }) => self.download_segment(req, transfer, od, state),
            (_, Transfer::Uploading { at, .. } | Transfer::Downloading { at, .. }) => {
                abort(at, Abort::CommandUnknown)
            }
            (_, Transfer::Idle) => abort(at, Abort::CommandUnknown),
        };
        Some(out)
    }

    fn initiate_upload(&mut self, at: (u16, u8), od: &dyn Dictionary) -> [u8; 8] {
        let value = match od.read(at.0, at.1) {
            Ok(v) => v,
            Err(a) => return abort(at, a),
        };
        let v = value.as_slice();
        if v.len() <= 4 {
            let mut data = [0; 4];
            data[..v.len()].copy_from_slice(v);
            // Expedited, size indicated, 4 − n bytes that hold no data.
            let n = (4 - v.len()) as u8;
            return response(0x43 | (n << 2), at, data);
        }
        self.transfer = Transfer::Uploading {
            at,
            value,
            sent: 0,
            toggle: 0,
        };
        response(0x41, at, (v.len() as u32).to_le_bytes())
    }

    fn upload_segment(&mut self, cs: u8, transfer: Transfer) -> [u8; 8] {
        let Transfer::Uploading {
            at,
            value,
            sent,
            toggle,
        } = transfer
        else {
            return abort((0, 0), Abort::CommandUnknown);
        };
        if (cs >> 4) & 1 != toggle {
            return abort(at, Abort::ToggleNotAlternated);
        }
        let rest = value.as_slice().get(sent..).unwrap_or(&[]);
        let n = rest.len().min(7);
        let last = n == rest.len();
        let mut out = [0u8; 8];
        out[1..=n].copy_from_slice(&rest[..n]);
        out[0] = (toggle << 4) | (((7 - n) as u8) << 1) | u8::from(last);
        if !last {
            self.transfer = Transfer::Uploading {
                at,
                value,
                sent: sent + n,
                toggle: toggle ^ 1,
            };
        }
        out
    }

    fn initiate_download(
        &mut self,
        req: &[u8; 8],
        at: (u16, u8),
        od: &mut dyn Dictionary,
        state: State,
    ) -> [u8; 8] {
        let (expedited, sized) = (req[0] & 0x02 != 0, req[0] & 0x01 != 0);
        if expedited {
            let n = if sized {
                usize::from((req[0] >> 2) & 0x03)
            } else {
                0
            };
            return match od.write(at.0, at.1, &req[4..8 - n], state) {
                Ok(()) => response(0x60, at, [0; 4]),
                Err(a) => abort(at, a),
            };
        }
        let size = sized.then(|| u32::from_le_bytes([req[4], req[5], req[6], req[7]]) as usize);
        if size.is_some_and(|s| s > MAX_VALUE) {
            return abort(at, Abort::LengthMismatch);
        }
        self.transfer = Transfer::Downloading {
            at,
            value: Value::default(),
            size,
            toggle: 0,
        };
        response(0x60, at, [0; 4])
    }

    fn download_segment(
        &mut self,
        req: &[u8; 8],
        transfer: Transfer,
        od: &mut dyn Dictionary,
        state: State,
    ) -> [u8; 8] {
        let Transfer::Downloading {
            at,
            mut value,
            size,
            toggle,
        } = transfer
        else {
            return abort((0, 0), Abort::CommandUnknown);
        };
        if (req[0] >> 4) & 1 != toggle {
            return abort(at, Abort::ToggleNotAlternated);
        }
        let n = 7 - usize::from((req[0] >> 1) & 0x07);
        let Some(dst) = value.bytes.get_mut(value.len..value.len + n) else {
            return abort(at, Abort::LengthMismatch);
        };
        dst.copy_from_slice(&req[1..=n]);
        value.len += n;
        let ack = 0x20 | (toggle << 4);
        if req[0] & 0x01 == 0 {
            self.transfer = Transfer::Downloading {
                at,
                value,
                size,
                toggle: toggle ^ 1,
            };
            return [ack, 0, 0, 0, 0, 0, 0, 0];
        }
        if size.is_some_and(|s| s != value.len) {
            return abort(at, Abort::LengthMismatch);
        }
        match od.write(at.0, at.1, value.as_slice(), state) {
            Ok(()) => [ack, 0, 0, 0, 0, 0, 0, 0],
            Err(a) => abort(at, a),
        }
    }
}

#[cfg(test)]
#[path = "tests_sdo.rs"]
mod tests;
