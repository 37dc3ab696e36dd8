//! The byte layout of a serialized FMU state.
//!
//! `magic(8) | guid length (u16 LE) | guid | payload length (u64 LE) |
//! payload | CRC-32 (u32 LE) of everything before it`. The payload is
//! postcard; it holds values only, no pointers, so a state restores in a
//! fresh process. A truncated, corrupted or foreign buffer is refused with a
//! message that says which check failed.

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

/// The payload of a framed state, after every check.
pub fn unframe<'a>(guid: &str, bytes: &'a [u8]) -> Result<&'a [u8], String> {
    let too_short = || format!("the serialized state is truncated ({} bytes)", bytes.len());
    if bytes.len() < 8 + 2 + 8 + 4 {
        return Err(too_short());
    }
    if &bytes[..8] != MAGIC {
        return Err("the buffer is not a serialized state of this FMU (bad magic)".into());
    }
    let (body, crc) = bytes.split_at(bytes.len() - 4);
    let guid_len = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    let guid_end = 10 + guid_len;
    if body.len() < guid_end + 8 {
        return Err(too_short());
    }
    let payload_len = u64::from_le_bytes(body[guid_end..guid_end + 8].try_into().expect("8 bytes"));
    if (body.len() - guid_end - 8) as u64 != payload_len {
        return Err(format!(
            "the serialized state is truncated or padded: {} payload bytes where the header says {payload_len}",
            body.len() - guid_end - 8
        ));
    }
    if crc32fast::hash(body) != u32::from_le_bytes(crc.try_into().expect("4 bytes")) {
        return Err("the serialized state is corrupted (CRC mismatch)".into());
    }
    let theirs = std::str::from_utf8(&body[10..guid_end]).unwrap_or("?");
    if theirs != guid {
        return Err(format!("the serialized state belongs to FMU {theirs}, not {guid}"));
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
        assert!(unframe("{g}", &framed[..framed.len() - 1]).unwrap_err().contains("truncated"));
        assert!(unframe("{g}", &framed[..5]).unwrap_err().contains("truncated"));
        let mut flipped = framed.clone();
        let in_payload = framed.len() - 4 - 2;
        flipped[in_payload] ^= 1;
        assert!(unframe("{g}", &flipped).unwrap_err().contains("corrupted"));
        assert!(unframe("{other}", &framed).unwrap_err().contains("belongs to"));
        assert!(unframe("{g}", b"not a state at all, really").unwrap_err().contains("magic"));
    }
}
