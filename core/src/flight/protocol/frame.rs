//! Framing: a message → postcard bytes → CRC-32 appended → COBS → `0x00`.
//!
//! ```text
//! frame  = cobs(payload ‖ crc32_le(payload)) ‖ 0x00
//! payload = postcard(message)            (1 to MAX_MESSAGE_LEN bytes)
//! ```
//!
//! The CRC is `CRC_32_ISO_HDLC` of the `crc` crate (the CRC-32 of zlib and
//! Ethernet: polynomial 0x04C11DB7, init 0xFFFFFFFF, reflected in and out,
//! xor-out 0xFFFFFFFF), over the postcard bytes only, appended as 4 bytes
//! little-endian. COBS (the `cobs` crate) removes every `0x00`, so `0x00`
//! only ever ends a frame. The encoded bytes between two delimiters are at
//! most [`MAX_FRAME_LEN`].
//!
//! [`FrameDecoder`] takes any bytes, in any chunks, and yields each frame
//! decoded or a [`FrameError`], counted in [`DecoderStats`]; it never panics
//! and, after any error, starts afresh at the next `0x00`.

use crc::{CRC_32_ISO_HDLC, Crc};
use serde::Serialize;
use serde::de::DeserializeOwned;

use super::messages::{Command, N_COMMAND_IDS, N_REPORT_IDS, Report};

/// Largest COBS-encoded frame, without its `0x00` delimiter \[bytes\].
pub const MAX_FRAME_LEN: usize = 256;

/// Largest postcard-encoded message \[bytes\]: with the CRC and COBS's
/// overhead it fits in [`MAX_FRAME_LEN`].
pub const MAX_MESSAGE_LEN: usize = 248;

/// CRC length \[bytes\].
pub const CRC_LEN: usize = 4;

/// Largest frame on the wire, delimiter included \[bytes\].
pub const MAX_WIRE_LEN: usize = MAX_FRAME_LEN + 1;

const _: () = assert!(cobs::max_encoding_length(MAX_MESSAGE_LEN + CRC_LEN) <= MAX_FRAME_LEN);

/// The frame CRC: CRC-32/ISO-HDLC.
pub const FRAME_CRC: Crc<u32> = Crc::<u32>::new(&CRC_32_ISO_HDLC);

/// A message type of one direction.
pub trait Message: Serialize + DeserializeOwned {
    /// Number of message ids (variant indices 0 to this − 1).
    const N_IDS: u32;
}

impl Message for Command {
    const N_IDS: u32 = N_COMMAND_IDS;
}

impl Message for Report {
    const N_IDS: u32 = N_REPORT_IDS;
}

/// Why a message could not be encoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum EncodeError {
    /// The message is longer than [`MAX_MESSAGE_LEN`], or `out` too small.
    #[error("frame: message too long for the frame or the buffer")]
    TooLong,
}

/// Why a received frame was rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum FrameError {
    /// More than [`MAX_FRAME_LEN`] bytes before a `0x00`.
    #[error("frame: longer than {MAX_FRAME_LEN} bytes")]
    Oversized,
    /// Not valid COBS.
    #[error("frame: invalid COBS")]
    Cobs,
    /// Decoded to fewer than 1 + [`CRC_LEN`] bytes.
    #[error("frame: too short")]
    TooShort,
    /// The CRC does not match.
    #[error("frame: CRC mismatch")]
    Crc,
    /// The CRC matches but the message id is unknown.
    #[error("frame: unknown message id {id}")]
    UnknownMessage {
        /// The id read.
        id: u32,
    },
    /// The CRC matches but the message does not decode.
    #[error("frame: malformed message")]
    Malformed,
    /// The message decodes but bytes are left over before the CRC.
    #[error("frame: trailing bytes after the message")]
    TrailingBytes,
}

/// Encodes `message` as one frame into `out`, delimiter included; returns
/// the frame's length.
pub fn encode_frame<M: Message>(message: &M, out: &mut [u8]) -> Result<usize, EncodeError> {
    let mut raw = [0u8; MAX_MESSAGE_LEN + CRC_LEN];
    let n = encode_payload(message, &mut raw)?;
    let crc = FRAME_CRC.checksum(raw.get(..n).ok_or(EncodeError::TooLong)?);
    raw.get_mut(n..n + CRC_LEN)
        .ok_or(EncodeError::TooLong)?
        .copy_from_slice(&crc.to_le_bytes());
    let src = raw.get(..n + CRC_LEN).ok_or(EncodeError::TooLong)?;
    let used = cobs::try_encode(src, out).map_err(|_| EncodeError::TooLong)?;
    *out.get_mut(used).ok_or(EncodeError::TooLong)? = 0;
    Ok(used + 1)
}

/// Encodes `message`'s postcard bytes (no CRC, no COBS) into `out`; returns
/// their length (at most [`MAX_MESSAGE_LEN`]).
pub fn encode_payload<M: Message>(message: &M, out: &mut [u8]) -> Result<usize, EncodeError> {
    let limit = out.len().min(MAX_MESSAGE_LEN);
    let buf = out.get_mut(..limit).ok_or(EncodeError::TooLong)?;
    postcard::to_slice(message, buf)
        .map(|b| b.len())
        .map_err(|_| EncodeError::TooLong)
}

/// Decodes one frame's COBS bytes (without the delimiter) in place.
pub fn decode_frame<M: Message>(frame: &mut [u8]) -> Result<M, FrameError> {
    if frame.len() > MAX_FRAME_LEN {
        return Err(FrameError::Oversized);
    }
    let n = cobs::decode_in_place(frame).map_err(|_| FrameError::Cobs)?;
    let decoded = frame.get(..n).ok_or(FrameError::Cobs)?;
    if n < 1 + CRC_LEN {
        return Err(FrameError::TooShort);
    }
    let (payload, crc) = decoded.split_at(n - CRC_LEN);
    let mut crc_le = [0u8; CRC_LEN];
    crc_le.copy_from_slice(crc);
    if FRAME_CRC.checksum(payload) != u32::from_le_bytes(crc_le) {
        return Err(FrameError::Crc);
    }
    decode_payload(payload)
}

/// Decodes a message from its postcard bytes (no CRC, no COBS); every byte
/// must belong to it.
pub fn decode_payload<M: Message>(payload: &[u8]) -> Result<M, FrameError> {
    let (id, _) = postcard::take_from_bytes::<u32>(payload).map_err(|_| FrameError::Malformed)?;
    if id >= M::N_IDS {
        return Err(FrameError::UnknownMessage { id });
    }
    match postcard::take_from_bytes::<M>(payload) {
        Ok((message, [])) => Ok(message),
        Ok(_) => Err(FrameError::TrailingBytes),
        Err(_) => Err(FrameError::Malformed),
    }
}

/// Counters of a [`FrameDecoder`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DecoderStats {
    /// Frames decoded.
    pub frames: u64,
    /// Bytes taken in.
    pub bytes: u64,
    /// [`FrameError::Oversized`].
    pub oversized: u32,
    /// [`FrameError::Cobs`] and [`FrameError::TooShort`].
    pub framing: u32,
    /// [`FrameError::Crc`].
    pub crc: u32,
    /// [`FrameError::UnknownMessage`], [`FrameError::Malformed`] and
    /// [`FrameError::TrailingBytes`].
    pub malformed: u32,
}

impl DecoderStats {
    fn count(&mut self, error: &FrameError) {
        let c = match error {
            FrameError::Oversized => &mut self.oversized,
            FrameError::Cobs | FrameError::TooShort => &mut self.framing,
            FrameError::Crc => &mut self.crc,
            FrameError::UnknownMessage { .. }
            | FrameError::Malformed
            | FrameError::TrailingBytes => &mut self.malformed,
        };
        *c = c.saturating_add(1);
    }

    /// Frames rejected, all reasons.
    pub fn errors(&self) -> u64 {
        u64::from(self.oversized)
            + u64::from(self.framing)
            + u64::from(self.crc)
            + u64::from(self.malformed)
    }
}

/// A stream decoder: bytes in, messages (or counted errors) out.
#[derive(Clone, Debug)]
pub struct FrameDecoder {
    buf: [u8; MAX_FRAME_LEN],
    len: usize,
    overflow: bool,
    stats: DecoderStats,
}

impl Default for FrameDecoder {
    fn default() -> Self {
        Self::new()
    }
}

impl FrameDecoder {
    /// An empty decoder.
    pub const fn new() -> FrameDecoder {
        FrameDecoder {
            buf: [0; MAX_FRAME_LEN],
            len: 0,
            overflow: false,
            stats: DecoderStats {
                frames: 0,
                bytes: 0,
                oversized: 0,
                framing: 0,
                crc: 0,
                malformed: 0,
            },
        }
    }

    /// The counters.
    pub fn stats(&self) -> &DecoderStats {
        &self.stats
    }

    /// Drops a partial frame (e.g. after the port was reopened).
    pub fn reset(&mut self) {
        self.len = 0;
        self.overflow = false;
    }

    /// Takes one byte; at a delimiter returns the frame's message or error
    /// (an empty frame, `0x00 0x00`, is skipped silently).
    pub fn push_byte<M: Message>(&mut self, byte: u8) -> Option<Result<M, FrameError>> {
        self.stats.bytes += 1;
        if byte != 0 {
            self.take(&[byte]);
            return None;
        }
        self.end_frame()
    }

    /// Takes `bytes` and calls `on_frame` with every frame they complete.
    /// Same results as [`FrameDecoder::push_byte`] byte by byte, but the
    /// bytes between delimiters are found and copied a run at a time.
    pub fn push<M: Message>(
        &mut self,
        bytes: &[u8],
        mut on_frame: impl FnMut(Result<M, FrameError>),
    ) {
        self.stats.bytes += bytes.len() as u64;
        let mut rest = bytes;
        while let Some(end) = rest.iter().position(|&b| b == 0) {
            let (run, after) = rest.split_at(end);
            self.take(run);
            if let Some(r) = self.end_frame() {
                on_frame(r);
            }
            rest = after.get(1..).unwrap_or(&[]);
        }
        self.take(rest);
    }

    /// Appends non-delimiter bytes to the frame being received, or marks it
    /// oversized if they do not fit.
    fn take(&mut self, run: &[u8]) {
        if run.is_empty() || self.overflow {
            return;
        }
        match self.buf.get_mut(self.len..self.len + run.len()) {
            Some(dst) => {
                dst.copy_from_slice(run);
                self.len += run.len();
            }
            None => self.overflow = true,
        }
    }

    /// Ends the frame being received at a delimiter: its message or error,
    /// counted, or `None` for an empty frame.
    fn end_frame<M: Message>(&mut self) -> Option<Result<M, FrameError>> {
        let result = if self.overflow {
            Some(Err(FrameError::Oversized))
        } else if self.len == 0 {
            None
        } else {
            let frame = self.buf.get_mut(..self.len).unwrap_or(&mut []);
            Some(decode_frame(frame))
        };
        self.reset();
        match &result {
            Some(Ok(_)) => self.stats.frames += 1,
            Some(Err(e)) => self.stats.count(e),
            None => {}
        }
        result
    }
}

/// A fixed-capacity byte queue of whole outgoing frames (no allocation):
/// the transport writes [`Outbox::pending`] and then
/// [`Outbox::consume`]s what it wrote.
#[derive(Clone, Debug)]
pub struct Outbox<const N: usize> {
    buf: [u8; N],
    len: usize,
    dropped: u32,
}

impl<const N: usize> Default for Outbox<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> Outbox<N> {
    /// An empty outbox.
    pub const fn new() -> Self {
        Outbox {
            buf: [0; N],
            len: 0,
            dropped: 0,
        }
    }

    /// Queues `message` as one frame; `false` (and counted in
    /// [`Outbox::dropped`]) if it does not fit, in which case nothing is queued.
    pub fn push<M: Message>(&mut self, message: &M) -> bool {
        let mut frame = [0u8; MAX_WIRE_LEN];
        let queued = match encode_frame(message, &mut frame) {
            Ok(n) => match (self.buf.get_mut(self.len..self.len + n), frame.get(..n)) {
                (Some(dst), Some(src)) => {
                    dst.copy_from_slice(src);
                    self.len += n;
                    true
                }
                _ => false,
            },
            Err(_) => false,
        };
        if !queued {
            self.dropped = self.dropped.saturating_add(1);
        }
        queued
    }

    /// The bytes waiting to be sent.
    pub fn pending(&self) -> &[u8] {
        self.buf.get(..self.len).unwrap_or(&[])
    }

    /// Removes the first `n` pending bytes (those the transport wrote).
    pub fn consume(&mut self, n: usize) {
        let n = n.min(self.len);
        self.buf.copy_within(n..self.len, 0);
        self.len -= n;
    }

    /// Copies as many pending bytes as fit into `out`, removes them, and
    /// returns how many.
    pub fn drain_into(&mut self, out: &mut [u8]) -> usize {
        let n = out.len().min(self.len);
        if let (Some(dst), Some(src)) = (out.get_mut(..n), self.buf.get(..n)) {
            dst.copy_from_slice(src);
        }
        self.consume(n);
        n
    }

    /// Frames dropped because the outbox was full.
    pub fn dropped(&self) -> u32 {
        self.dropped
    }

    /// Empties the outbox.
    pub fn clear(&mut self) {
        self.len = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_frame_round_trips_and_ends_with_the_only_zero() {
        let cmd = Command::Arm { seq: 0 };
        let mut out = [0u8; MAX_WIRE_LEN];
        let Ok(n) = encode_frame(&cmd, &mut out) else {
            panic!("encode")
        };
        let frame = &out[..n];
        assert_eq!(frame.last(), Some(&0));
        assert!(frame[..n - 1].iter().all(|&b| b != 0));
        let mut d = FrameDecoder::new();
        let mut got = None;
        d.push::<Command>(frame, |r| got = Some(r));
        assert_eq!(got, Some(Ok(cmd)));
        assert_eq!(d.stats().frames, 1);
    }

    #[test]
    fn an_oversized_frame_is_counted_once_and_the_next_frame_decodes() {
        let mut d = FrameDecoder::new();
        let mut errors = 0;
        d.push::<Command>(&[0x11; MAX_FRAME_LEN + 40], |_| errors += 1);
        let mut out = [0u8; MAX_WIRE_LEN];
        let Ok(n) = encode_frame(&Command::Disarm { seq: 9 }, &mut out) else {
            panic!("encode")
        };
        let mut got = None;
        d.push::<Command>(&[0], |r| got = Some(r));
        assert_eq!(got, Some(Err(FrameError::Oversized)));
        d.push::<Command>(&out[..n], |r| got = Some(r));
        assert_eq!(got, Some(Ok(Command::Disarm { seq: 9 })));
        assert_eq!(errors, 0);
        assert_eq!(d.stats().oversized, 1);
    }

    #[test]
    fn push_in_any_chunks_gives_what_push_byte_gives() {
        use crate::sim::rng::Rng;
        let mut rng = Rng::new(7);
        // A stream of good frames, garbage, runs of zeros and an oversized run.
        let mut stream = std::vec::Vec::new();
        for k in 0..200u16 {
            let mut out = [0u8; MAX_WIRE_LEN];
            let Ok(n) = encode_frame(&Command::Disarm { seq: k }, &mut out) else {
                panic!("encode")
            };
            stream.extend_from_slice(&out[..n]);
            match k % 7 {
                0 => stream.extend(core::iter::repeat_n(0x33, MAX_FRAME_LEN + 5)),
                1 => stream.extend_from_slice(&[0, 0, 0]),
                2 => stream.extend_from_slice(&[5, 1, 2, 0]),
                _ => {}
            }
        }
        // Corrupt 1 % of the bytes.
        for b in stream.iter_mut() {
            if rng.uniform() < 0.01 {
                *b = (rng.uniform() * 256.0) as u8;
            }
        }
        let mut one = FrameDecoder::new();
        let mut want = std::vec::Vec::new();
        for &b in &stream {
            if let Some(r) = one.push_byte::<Command>(b) {
                want.push(r);
            }
        }
        let mut chunked = FrameDecoder::new();
        let mut got = std::vec::Vec::new();
        let mut rest = &stream[..];
        while !rest.is_empty() {
            let n = ((rng.uniform() * 300.0) as usize).max(1).min(rest.len());
            let (chunk, after) = rest.split_at(n);
            chunked.push::<Command>(chunk, |r| got.push(r));
            rest = after;
        }
        assert!(want.len() > 150, "{} frames", want.len());
        assert_eq!(got, want);
        assert_eq!(chunked.stats(), one.stats());
    }
}
