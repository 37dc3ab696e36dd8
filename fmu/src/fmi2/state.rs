//! The byte layout of a serialized FMU state.
//!
//! `magic(8) | guid length (u16 LE) | guid | payload length (u64 LE) |
//! payload | CRC-32 (u32 LE) of everything before it`. The payload is
//! postcard; it holds values only, no pointers, so a state restores in a
//! fresh process. A truncated, corrupted or foreign buffer is refused with a
//! [`FrameError`] that says which check failed.

const MAGIC: &[u8; 8] = b"FMI2STv1";

/// Frames `payload` for the FMU whose GUID is `guid`.
pub fn frame(guid: &str, payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(8 + 2 + guid.len() + 8 + payload.len() + 4);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&(guid.len() as u16).to_le_bytes());
    out.extend_from_slice(guid.as_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(payload);
    let crc = crc32fast::hash(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    out
}

/// Why a buffer is not a framed state of this FMU: which check failed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FrameError {
    /// Shorter than the fixed parts of a frame.
    #[error("the serialized state is truncated ({len} bytes)")]
    Truncated { len: usize },
    #[error("the buffer is not a serialized state of this FMU (bad magic)")]
    BadMagic,
    /// The payload is not as long as the header says.
    #[error("the serialized state is truncated or padded: {actual} payload bytes where the header says {header}")]
    PayloadLength { actual: u64, header: u64 },
    #[error("the serialized state is corrupted (CRC mismatch)")]
    Corrupted,
    /// Framed by another FMU (`theirs` is `?` when not UTF-8).
    #[error("the serialized state belongs to FMU {theirs}, not {ours}")]
    ForeignGuid { theirs: String, ours: String },
}

/// The payload of a framed state, after every check.
pub fn unframe<'a>(guid: &str, bytes: &'a [u8]) -> Result<&'a [u8], FrameError> {
    let too_short = FrameError::Truncated { len: bytes.len() };
    if bytes.len() < 8 + 2 + 8 + 4 {
        return Err(too_short);
    }
    if &bytes[..8] != MAGIC {
        return Err(FrameError::BadMagic);
    }
    let (body, crc) = bytes.split_at(bytes.len() - 4);
    let guid_len = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    let guid_end = 10 + guid_len;
    if body.len() < guid_end + 8 {
        return Err(too_short);
    }
    let payload_len = u64::from_le_bytes(body[guid_end..guid_end + 8].try_into().expect("8 bytes"));
    let actual = (body.len() - guid_end - 8) as u64;
    if actual != payload_len {
        return Err(FrameError::PayloadLength { actual, header: payload_len });
    }
    if crc32fast::hash(body) != u32::from_le_bytes(crc.try_into().expect("4 bytes")) {
        return Err(FrameError::Corrupted);
    }
    let theirs = std::str::from_utf8(&body[10..guid_end]).unwrap_or("?");
    if theirs != guid {
        return Err(FrameError::ForeignGuid { theirs: theirs.to_string(), ours: guid.to_string() });
    }
    Ok(&body[guid_end + 8..])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_and_refuses_every_damage() {
        let framed = frame("{g}", b"payload");
        assert_eq!(unframe("{g}", &framed).unwrap(), b"payload");
        let cut = unframe("{g}", &framed[..framed.len() - 1]).unwrap_err();
        assert_eq!(cut, FrameError::PayloadLength { actual: 6, header: 7 });
        assert_eq!(
            cut.to_string(),
            "the serialized state is truncated or padded: 6 payload bytes where the header says 7"
        );
        let short = unframe("{g}", &framed[..5]).unwrap_err();
        assert_eq!(short, FrameError::Truncated { len: 5 });
        assert_eq!(short.to_string(), "the serialized state is truncated (5 bytes)");
        let mut flipped = framed.clone();
        let in_payload = framed.len() - 4 - 2;
        flipped[in_payload] ^= 1;
        assert_eq!(unframe("{g}", &flipped).unwrap_err(), FrameError::Corrupted);
        let foreign = unframe("{other}", &framed).unwrap_err();
        assert_eq!(foreign.to_string(), "the serialized state belongs to FMU {g}, not {other}");
        assert_eq!(unframe("{g}", b"not a state at all, really").unwrap_err(), FrameError::BadMagic);
    }
}
