//! MAVLink on the wire, through the `mavlink` crate only (its framing, CRC
//! and CRC_EXTRA tables, common dialect): one datagram in → the messages it
//! holds, with everything else counted; one message out → one MAVLink 2
//! frame.

use mavlink::dialects::common::MavMessage;
use mavlink::{MAVLinkMessageRaw, MavHeader, MavlinkReader, Message};

/// What arrived on the MAVLink side, since start.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct WireStats {
    /// Datagrams received.
    pub datagrams: u64,
    /// Messages decoded (a good CRC and a payload the dialect parses).
    pub messages: u64,
    /// Datagrams with anything else in them: no whole frame (garbage,
    /// truncated), bytes outside frames, or a frame the dialect cannot parse.
    pub rejected_datagrams: u64,
    /// Bytes outside any CRC-valid frame (garbage, truncated or corrupted
    /// frames).
    pub garbage_bytes: u64,
    /// CRC-valid frames whose payload the dialect refused (e.g. an enum
    /// value it does not know).
    pub unparsed_frames: u64,
    /// Messages the bridge could not encode (never expected).
    pub encode_errors: u64,
}

fn raw_len(raw: &MAVLinkMessageRaw) -> usize {
    match raw {
        MAVLinkMessageRaw::V1(m) => m.raw_bytes().len(),
        MAVLinkMessageRaw::V2(m) => m.raw_bytes().len(),
    }
}

/// Decodes the MAVLink 1 or 2 frames in `datagram`, calling `on_message`
/// for each message; garbage, truncated frames and bad CRCs are skipped and
/// counted in `stats`. Never panics.
pub fn decode_datagram(
    datagram: &[u8],
    stats: &mut WireStats,
    mut on_message: impl FnMut(MavHeader, MavMessage),
) {
    stats.datagrams += 1;
    let mut reader = MavlinkReader::new(datagram);
    let mut in_frames = 0usize;
    let mut clean = true;
    // Each read returns the next CRC-valid frame, skipping what is not one;
    // the end of the datagram ends the loop.
    while let Ok(raw) = reader.read_any_raw_message::<MavMessage>() {
        in_frames += raw_len(&raw);
        match MavMessage::parse(raw.version(), raw.message_id(), raw.payload()) {
            Ok(message) => {
                stats.messages += 1;
                let header = MavHeader {
                    system_id: raw.system_id(),
                    component_id: raw.component_id(),
                    sequence: raw.sequence(),
                };
                on_message(header, message);
            }
            Err(_) => {
                stats.unparsed_frames += 1;
                clean = false;
            }
        }
    }
    let garbage = datagram.len().saturating_sub(in_frames);
    stats.garbage_bytes += garbage as u64;
    if garbage > 0 || !clean || in_frames == 0 {
        stats.rejected_datagrams += 1;
    }
}

/// `message` as one MAVLink 2 frame from `header`, or `None` if the crate
/// refuses it (counted in `stats`).
pub fn encode(header: MavHeader, message: &MavMessage, stats: &mut WireStats) -> Option<Vec<u8>> {
    let mut out = Vec::with_capacity(64);
    match mavlink::write_v2_msg(&mut out, header, message) {
        Ok(_) => Some(out),
        Err(_) => {
            stats.encode_errors += 1;
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mavlink::dialects::common::{HEARTBEAT_DATA, PARAM_REQUEST_LIST_DATA};

    fn header() -> MavHeader {
        MavHeader {
            system_id: 255,
            component_id: 190,
            sequence: 7,
        }
    }

    #[test]
    fn a_frame_round_trips_and_garbage_is_counted() {
        let mut stats = WireStats::default();
        let hb = MavMessage::HEARTBEAT(HEARTBEAT_DATA::default());
        let Some(frame) = encode(header(), &hb, &mut stats) else {
            panic!("encode")
        };
        let mut got = Vec::new();
        decode_datagram(&frame, &mut stats, |h, m| got.push((h, m)));
        assert_eq!(got.len(), 1);
        assert_eq!(got[0].0, header());
        assert_eq!(stats.rejected_datagrams, 0);

        // Two frames and garbage around them: both messages, the garbage counted.
        let list = MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
            target_system: 1,
            target_component: 1,
        });
        let Some(second) = encode(header(), &list, &mut stats) else {
            panic!("encode")
        };
        let mut datagram = b"junk".to_vec();
        datagram.extend_from_slice(&frame);
        datagram.extend_from_slice(&[0xfd, 0x09]);
        datagram.extend_from_slice(&second);
        got.clear();
        decode_datagram(&datagram, &mut stats, |h, m| got.push((h, m)));
        assert_eq!(got.len(), 2);
        assert_eq!(stats.garbage_bytes, 6);
        assert_eq!(stats.rejected_datagrams, 1);

        // Truncated and bit-flipped frames: nothing decoded, each counted.
        got.clear();
        decode_datagram(&frame[..frame.len() - 1], &mut stats, |h, m| {
            got.push((h, m))
        });
        let mut flipped = frame.clone();
        flipped[8] ^= 0x10;
        decode_datagram(&flipped, &mut stats, |h, m| got.push((h, m)));
        decode_datagram(&[], &mut stats, |h, m| got.push((h, m)));
        assert!(got.is_empty());
        assert_eq!(stats.rejected_datagrams, 4);
        assert_eq!(stats.datagrams, 5);
        assert_eq!(stats.messages, 3);
    }
}
