//! FMU state (FMI 2.0 §2.1.8): snapshots of an instance, as in-memory
//! handles (`fmi2GetFMUstate`/`fmi2SetFMUstate`) and as byte blobs
//! (`fmi2SerializeFMUstate`/`fmi2DeSerializeFMUstate`).
//!
//! A snapshot holds values only (no pointers): the state machine mode, time,
//! experiment, every variable value and the model's state. A serialised
//! snapshot is
//!
//! ```text
//! "AUVFMUST" | version u32 | GUID length u32 | GUID | payload length u64 | payload | SHA-256
//! ```
//!
//! (integers little-endian, payload in bincode's fixed-width encoding, the
//! SHA-256 over everything before it). Deserialisation treats the bytes as
//! hostile: magic, version, GUID, exact length and checksum are checked before
//! the payload is decoded, decoding is bounded by the payload length, and the
//! decoded snapshot must fit the FMU's variable table.

use bincode::Options;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::instance::Experiment;
use crate::state::Mode;
use crate::values::Values;

/// Marks a serialised FMU state.
pub const MAGIC: [u8; 8] = *b"AUVFMUST";
/// Version of the serialised layout.
pub const VERSION: u32 = 1;
/// Longest GUID a blob may carry.
const MAX_GUID: usize = 256;

/// Everything an instance needs to continue from a saved point.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Snapshot<M> {
    /// State-machine mode at the save.
    pub mode: Mode,
    /// Simulation time.
    pub time: f64,
    /// `fmi2LastSuccessfulTime`.
    pub last_successful_time: f64,
    /// Whether the outputs in `values` are current (Initialization Mode).
    pub outputs_current: bool,
    /// `fmi2Terminated` status.
    pub terminate_requested: bool,
    /// `fmi2SetupExperiment` values.
    pub experiment: Experiment,
    /// Every variable value.
    pub values: Values,
    /// The model, once initialised.
    pub model: Option<M>,
}

fn codec() -> impl Options {
    bincode::DefaultOptions::new()
        .with_fixint_encoding()
        .with_little_endian()
        .reject_trailing_bytes()
}

/// Why a serialized FMU state was refused (or could not be written).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum SnapshotError {
    /// The model could not be serialised.
    Encode(String),
    /// The blob ends before `what`.
    Truncated(&'static str),
    /// Not this project's layout.
    WrongMagic,
    /// Another layout version.
    Version(u32),
    /// A GUID length no FMU has.
    GuidLength(usize),
    /// The state of another FMU.
    OtherFmu {
        /// The GUID in the blob.
        stored: String,
        /// This FMU's GUID.
        own: String,
    },
    /// The length after the header does not match the payload length.
    Length {
        /// Bytes after the header.
        found: usize,
        /// The payload length the header gives.
        payload: u64,
    },
    /// The SHA-256 checksum does not match.
    Checksum,
    /// The payload does not decode.
    Decode(String),
}

impl std::fmt::Display for SnapshotError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SnapshotError::Encode(e) => write!(f, "cannot serialise the FMU state: {e}"),
            SnapshotError::Truncated(what) => {
                write!(f, "truncated serialized FMU state: {what} missing")
            }
            SnapshotError::WrongMagic => {
                f.write_str("not a serialized FMU state of this project (wrong magic)")
            }
            SnapshotError::Version(v) => write!(
                f,
                "serialized FMU state has layout version {v}, this FMU reads {VERSION}"
            ),
            SnapshotError::GuidLength(n) => {
                write!(f, "serialized FMU state: GUID length {n} is implausible")
            }
            SnapshotError::OtherFmu { stored, own } => write!(
                f,
                "serialized FMU state belongs to GUID '{stored}', this FMU is '{own}'"
            ),
            SnapshotError::Length { found, payload } => write!(
                f,
                "serialized FMU state has {found} bytes after the header, expected payload \
                 {payload} + 32"
            ),
            SnapshotError::Checksum => {
                f.write_str("serialized FMU state is corrupted (checksum mismatch)")
            }
            SnapshotError::Decode(e) => write!(f, "serialized FMU state does not decode: {e}"),
        }
    }
}

impl std::error::Error for SnapshotError {}

/// Serialise `snapshot` for an FMU with `guid`.
pub fn encode<M: Serialize>(guid: &str, snapshot: &Snapshot<M>) -> Result<Vec<u8>, SnapshotError> {
    let payload = codec()
        .serialize(snapshot)
        .map_err(|e| SnapshotError::Encode(e.to_string()))?;
    let mut out = Vec::with_capacity(8 + 4 + 4 + guid.len() + 8 + payload.len() + 32);
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&VERSION.to_le_bytes());
    out.extend_from_slice(&(guid.len() as u32).to_le_bytes());
    out.extend_from_slice(guid.as_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&payload);
    let checksum = Sha256::digest(&out);
    out.extend_from_slice(&checksum);
    Ok(out)
}

fn take<'a>(bytes: &mut &'a [u8], n: usize, what: &'static str) -> Result<&'a [u8], SnapshotError> {
    if bytes.len() < n {
        return Err(SnapshotError::Truncated(what));
    }
    let (head, rest) = bytes.split_at(n);
    *bytes = rest;
    Ok(head)
}

fn u32_le(b: &[u8]) -> u32 {
    let mut a = [0u8; 4];
    a.copy_from_slice(b);
    u32::from_le_bytes(a)
}

fn u64_le(b: &[u8]) -> u64 {
    let mut a = [0u8; 8];
    a.copy_from_slice(b);
    u64::from_le_bytes(a)
}

/// Decode a blob produced by [`encode`] for the same `guid`.
pub fn decode<M: DeserializeOwned>(guid: &str, blob: &[u8]) -> Result<Snapshot<M>, SnapshotError> {
    let mut rest = blob;
    if take(&mut rest, 8, "magic")? != MAGIC {
        return Err(SnapshotError::WrongMagic);
    }
    let version = u32_le(take(&mut rest, 4, "version")?);
    if version != VERSION {
        return Err(SnapshotError::Version(version));
    }
    let guid_len = u32_le(take(&mut rest, 4, "GUID length")?) as usize;
    if guid_len > MAX_GUID {
        return Err(SnapshotError::GuidLength(guid_len));
    }
    let stored = take(&mut rest, guid_len, "GUID")?;
    if stored != guid.as_bytes() {
        return Err(SnapshotError::OtherFmu {
            stored: String::from_utf8_lossy(stored).into_owned(),
            own: guid.to_owned(),
        });
    }
    let payload_len = u64_le(take(&mut rest, 8, "payload length")?);
    let expected = payload_len.checked_add(32);
    if expected != Some(rest.len() as u64) {
        return Err(SnapshotError::Length {
            found: rest.len(),
            payload: payload_len,
        });
    }
    let payload_len = payload_len as usize;
    let (payload, checksum) = rest.split_at(payload_len);
    let header_and_payload = &blob[..blob.len() - 32];
    if Sha256::digest(header_and_payload).as_slice() != checksum {
        return Err(SnapshotError::Checksum);
    }
    codec()
        .with_limit(payload_len as u64)
        .deserialize(payload)
        .map_err(|e| SnapshotError::Decode(e.to_string()))
}

/// An in-memory FMU state handed to the host as `fmi2FMUstate`; `repr(C)`
/// with the marker first, so that checking a pointer reads its first 8 bytes.
#[repr(C)]
pub struct StateHandle<M> {
    /// [`handle_magic`] of the FMU that made it.
    pub magic: u64,
    /// The snapshot.
    pub snapshot: Snapshot<M>,
}

/// A per-FMU marker for state handles (FNV-1a of the GUID), so that a state
/// of another FMU type is refused. `const` so that callers can evaluate it
/// at compile time for their FMU's GUID.
pub const fn handle_magic(guid: &str) -> u64 {
    let bytes = guid.as_bytes();
    let mut h = 0xcbf2_9ce4_8422_2325_u64;
    let mut i = 0;
    while i < bytes.len() {
        h = (h ^ bytes[i] as u64).wrapping_mul(0x0000_0100_0000_01b3);
        i += 1;
    }
    h
}
