//! The MAVLink side of `quadlab sitl --mavlink` and `quadlab bridge`: the
//! address, the UDP socket, and one [`Endpoint`] that moves datagrams and
//! lab-protocol bytes through lab's [`Bridge`] (the translation lives
//! there; see docs/mavlink.md).

use std::net::{SocketAddr, ToSocketAddrs, UdpSocket};
use std::str::FromStr;

use anyhow::{Context, Result, anyhow, bail};
use quadlab_lab::mavlink::{Bridge, BridgeConfig};

/// Largest datagram read \[bytes\] (a MAVLink 2 frame is at most 280).
const MAX_DATAGRAM: usize = 2048;

/// Where MAVLink goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MavlinkAddr {
    /// `udpout:HOST:PORT`: send to a ground station listening there (QGroundControl
    /// and MAVProxy listen on 127.0.0.1:14550), answer from our own port.
    UdpOut(SocketAddr),
    /// `udpin:HOST:PORT`: listen there and answer whoever sent last.
    UdpIn(SocketAddr),
}

impl FromStr for MavlinkAddr {
    type Err = anyhow::Error;

    fn from_str(text: &str) -> Result<MavlinkAddr> {
        let usage = || {
            anyhow!(
                "mavlink: expected udpout:HOST:PORT or udpin:HOST:PORT (e.g. udpout:127.0.0.1:14550), got '{text}'"
            )
        };
        let (kind, rest) = text.split_once(':').ok_or_else(usage)?;
        if !matches!(kind, "udpout" | "udpin") || !rest.contains(':') {
            return Err(usage());
        }
        let addr = rest
            .to_socket_addrs()
            .map_err(|e| anyhow!("mavlink: cannot resolve '{rest}': {e}"))?
            .next()
            .ok_or_else(|| anyhow!("mavlink: '{rest}' resolves to no address"))?;
        Ok(match kind {
            "udpout" => MavlinkAddr::UdpOut(addr),
            _ => MavlinkAddr::UdpIn(addr),
        })
    }
}

impl std::fmt::Display for MavlinkAddr {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            MavlinkAddr::UdpOut(a) => write!(f, "udpout:{a}"),
            MavlinkAddr::UdpIn(a) => write!(f, "udpin:{a}"),
        }
    }
}

/// The bridge on a UDP socket.
pub struct Endpoint {
    bridge: Bridge,
    socket: UdpSocket,
    peer: Option<SocketAddr>,
    learn_peer: bool,
    send_errors: u64,
}

impl Endpoint {
    /// Opens the socket for `addr`; `gcs_timeout_s` is the ground-station
    /// HEARTBEAT timeout \[s\].
    pub fn open(addr: MavlinkAddr, gcs_timeout_s: f64) -> Result<Endpoint> {
        let bridge = Bridge::new(BridgeConfig {
            gcs_timeout_s,
            ..BridgeConfig::default()
        })?;
        let (socket, peer) = match addr {
            MavlinkAddr::UdpOut(target) => {
                let any: SocketAddr = if target.is_ipv4() {
                    ([0, 0, 0, 0], 0).into()
                } else {
                    ([0u16; 8], 0).into()
                };
                (UdpSocket::bind(any), Some(target))
            }
            MavlinkAddr::UdpIn(local) => (UdpSocket::bind(local), None),
        };
        let socket = socket.with_context(|| format!("mavlink: cannot open {addr}"))?;
        socket
            .set_nonblocking(true)
            .context("mavlink: non-blocking socket")?;
        Ok(Endpoint {
            bridge,
            socket,
            peer,
            learn_peer: matches!(addr, MavlinkAddr::UdpIn(_)),
            send_errors: 0,
        })
    }

    /// Our local address.
    pub fn local_addr(&self) -> Option<SocketAddr> {
        self.socket.local_addr().ok()
    }

    /// The bridge (its counters).
    pub fn bridge(&self) -> &Bridge {
        &self.bridge
    }

    /// One round at `now_s` \[s\]: datagrams in, `from_vehicle` in, time,
    /// then what the vehicle should get appended to `to_vehicle` and the
    /// frames for the ground station sent.
    pub fn exchange(&mut self, now_s: f64, from_vehicle: &[u8], to_vehicle: &mut Vec<u8>) {
        let mut buf = [0u8; MAX_DATAGRAM];
        loop {
            match self.socket.recv_from(&mut buf) {
                Ok((n, from)) => {
                    if self.learn_peer {
                        self.peer = Some(from);
                    }
                    self.bridge.on_datagram(now_s, buf.get(..n).unwrap_or(&[]));
                }
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => break,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                // An ICMP "port unreachable" from an earlier send, or the
                // like: nothing to read now.
                Err(_) => break,
            }
        }
        self.bridge.on_lab_bytes(now_s, from_vehicle);
        self.bridge.tick(now_s);
        self.bridge.drain_lab_output(to_vehicle);
        while let Some(frame) = self.bridge.pop_frame() {
            if let Some(peer) = self.peer
                && self.socket.send_to(&frame, peer).is_err()
            {
                // Nobody listening yet: dropped, as on a radio link.
                self.send_errors += 1;
            }
        }
    }

    /// One line of counters, for stderr.
    pub fn summary(&self) -> String {
        let w = self.bridge.wire_stats();
        let s = self.bridge.stats();
        format!(
            "{} datagrams in ({} messages, {} rejected: {} bytes of garbage, {} unparsable frames), \
             {} frames out ({} not delivered), {} GCS heartbeats, {} GCS losses",
            w.datagrams,
            w.messages,
            w.rejected_datagrams,
            w.garbage_bytes,
            w.unparsed_frames,
            s.frames_out,
            self.send_errors,
            s.gcs_heartbeats,
            s.gcs_losses
        )
    }
}

/// Checks a `--gcs-timeout` value \[s\].
pub fn check_gcs_timeout(seconds: f64) -> Result<f64> {
    if !(1.0..=60.0).contains(&seconds) {
        bail!("--gcs-timeout: must be in [1, 60] s, got {seconds}");
    }
    Ok(seconds)
}

/// The lab-protocol bytes of a serial client, passed on to the vehicle a
/// whole frame at a time (up to each `0x00`), so that the bridge's frames
/// can go in between without cutting one.
#[derive(Debug, Default)]
pub struct WholeFrames {
    partial: Vec<u8>,
}

impl WholeFrames {
    /// Adds `bytes`; returns what can go to the vehicle now.
    pub fn push(&mut self, bytes: &[u8]) -> Vec<u8> {
        self.partial.extend_from_slice(bytes);
        let end = match self.partial.iter().rposition(|&b| b == 0) {
            Some(i) => i + 1,
            // No delimiter in far more than a frame: pass it on (the vehicle's
            // decoder counts it as oversized).
            None if self.partial.len() > 4 * quadlab_core::flight::protocol::MAX_WIRE_LEN => {
                self.partial.len()
            }
            None => 0,
        };
        self.partial.drain(..end).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn addresses_parse_or_say_what_is_expected() {
        assert_eq!(
            "udpout:127.0.0.1:14550".parse::<MavlinkAddr>().ok(),
            Some(MavlinkAddr::UdpOut(([127, 0, 0, 1], 14550).into()))
        );
        assert_eq!(
            "udpin:0.0.0.0:14550".parse::<MavlinkAddr>().ok(),
            Some(MavlinkAddr::UdpIn(([0, 0, 0, 0], 14550).into()))
        );
        for bad in [
            "tcp:127.0.0.1:5760",
            "udpout:127.0.0.1",
            "14550",
            "udpin:1.2.3.4:x",
        ] {
            let Err(e) = bad.parse::<MavlinkAddr>() else {
                panic!("{bad}")
            };
            assert!(e.to_string().starts_with("mavlink: "), "{e}");
        }
    }

    #[test]
    fn client_bytes_go_on_a_whole_frame_at_a_time() {
        let mut w = WholeFrames::default();
        assert_eq!(w.push(&[1, 2]), Vec::<u8>::new());
        assert_eq!(w.push(&[3, 0, 4]), [1, 2, 3, 0]);
        assert_eq!(w.push(&[0]), [4, 0]);
    }
}
