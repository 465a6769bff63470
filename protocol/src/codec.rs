//! Envelope and encoding of protocol messages.
//!
//! Layout: 4 bytes magic `QWHL`, protocol version (u16, little endian), message kind (u8),
//! then the bincode 2 body (standard config). Every message type has a byte limit, checked
//! before decoding and passed to bincode so a hostile length prefix cannot allocate more.

use crate::PROTOCOL_VERSION;
use bincode::config::{self, Configuration, Limit, LittleEndian, Varint};
use serde::Serialize;
use serde::de::DeserializeOwned;
use thiserror::Error;

const MAGIC: [u8; 4] = *b"QWHL";
const HEADER_LEN: usize = 7;

/// A message type that travels on the wire.
pub trait WireMessage: Serialize + DeserializeOwned {
    /// Distinguishes message types so one cannot be decoded as another.
    const KIND: u8;
    /// Largest accepted encoded size in bytes, header included.
    const MAX_BYTES: usize;
}

#[derive(Debug, Error, PartialEq)]
pub enum DecodeError {
    #[error("payload of {len} bytes exceeds the {max}-byte limit")]
    TooLarge { len: usize, max: usize },
    #[error("payload of {0} bytes is shorter than the envelope")]
    TooShort(usize),
    #[error("payload does not start with the quietwheel magic")]
    BadMagic,
    #[error("protocol version {found}, this program speaks {expected}")]
    WrongVersion { found: u16, expected: u16 },
    #[error("message kind {found}, expected {expected}")]
    WrongKind { found: u8, expected: u8 },
    #[error("malformed body: {0}")]
    Malformed(String),
    #[error("{0} trailing bytes after the body")]
    TrailingBytes(usize),
    #[error("invalid content: {0}")]
    Invalid(String),
}

fn body_config<const N: usize>() -> Configuration<LittleEndian, Varint, Limit<N>> {
    config::standard().with_limit::<N>()
}

/// Encodes a message with its envelope.
pub fn encode<M: WireMessage>(message: &M) -> Vec<u8> {
    let mut out = Vec::with_capacity(64);
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&PROTOCOL_VERSION.to_le_bytes());
    out.push(M::KIND);
    // Serialising plain data structures into a Vec cannot fail.
    bincode::serde::encode_into_std_write(message, &mut out, config::standard())
        .expect("encoding into memory does not fail");
    out
}

/// Decodes a message, checking size, magic, version, kind and that nothing trails.
pub fn decode<M: WireMessage>(bytes: &[u8]) -> Result<M, DecodeError> {
    if bytes.len() > M::MAX_BYTES {
        return Err(DecodeError::TooLarge {
            len: bytes.len(),
            max: M::MAX_BYTES,
        });
    }
    if bytes.len() < HEADER_LEN {
        return Err(DecodeError::TooShort(bytes.len()));
    }
    if bytes[..4] != MAGIC {
        return Err(DecodeError::BadMagic);
    }
    let version = u16::from_le_bytes([bytes[4], bytes[5]]);
    if version != PROTOCOL_VERSION {
        return Err(DecodeError::WrongVersion {
            found: version,
            expected: PROTOCOL_VERSION,
        });
    }
    if bytes[6] != M::KIND {
        return Err(DecodeError::WrongKind {
            found: bytes[6],
            expected: M::KIND,
        });
    }
    let body = &bytes[HEADER_LEN..];
    // bincode's allocation limit is a compile-time constant: use the smallest tier that
    // holds the type's limit, so a hostile length prefix cannot claim more memory.
    let decoded = if M::MAX_BYTES <= 1 << 16 {
        bincode::serde::decode_from_slice(body, body_config::<{ 1 << 16 }>())
    } else if M::MAX_BYTES <= 1 << 20 {
        bincode::serde::decode_from_slice(body, body_config::<{ 1 << 20 }>())
    } else {
        bincode::serde::decode_from_slice(body, body_config::<{ 1 << 26 }>())
    };
    let (message, used): (M, usize) = decoded.map_err(|e| DecodeError::Malformed(e.to_string()))?;
    if used != body.len() {
        return Err(DecodeError::TrailingBytes(body.len() - used));
    }
    Ok(message)
}
