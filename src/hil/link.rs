//! The byte link to an autopilot: serial (USB CDC or UART), TCP server (PX4 SITL connects to
//! 4560 + instance), TCP client, or UDP, split into a reading half and a writing half that
//! speak MAVLink 2 frames.
//!
//! Every wait is bounded: reads poll with a short time-out that is retried until the caller's
//! deadline, and failures come back as a typed [`LinkError`].

use super::codec::{DecodeStats, Frame, FrameDecoder, FrameEncoder};
use mavlink::dialects::common::MavMessage;
use serialport::SerialPort;
use std::fmt;
use std::io::{self, Read, Write};
use std::net::{Shutdown, SocketAddr, TcpListener, TcpStream, ToSocketAddrs, UdpSocket};
use std::str::FromStr;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Baud rate of a HITL serial link unless told otherwise (PX4 needs > 5000 B/s for HIL).
pub const DEFAULT_SERIAL_BAUD: u32 = 921_600;
/// PX4 SITL instance `i` connects to TCP port `SITL_BASE_PORT + i`.
pub const SITL_BASE_PORT: u16 = crate::campaign::px4_sitl::PX4_SIM_BASE_PORT;

/// A failure of the link, typed so the rig can report what it was waiting for.
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    /// Nothing arrived in time.
    #[error("timed out after {:.3} s waiting for {waiting_for}", after.as_secs_f64())]
    Timeout {
        waiting_for: &'static str,
        after: Duration,
    },
    /// The peer closed the connection (EOF, reset, hang-up).
    #[error("link closed by the peer")]
    Closed,
    /// Any other operating-system error.
    #[error("{context}: {source}")]
    Io {
        context: String,
        #[source]
        source: io::Error,
    },
    /// A link description that cannot be used (bad address, unknown scheme).
    #[error("invalid link `{spec}`: {reason}")]
    InvalidSpec { spec: String, reason: String },
    /// The peer violated the protocol in a way the rig cannot continue from.
    #[error("protocol error: {0}")]
    Protocol(String),
}

impl LinkError {
    /// Exit code for the command line: invalid input 2, infrastructure 3.
    pub fn exit_code(&self) -> u8 {
        match self {
            LinkError::InvalidSpec { .. } => crate::basics::diag::EXIT_INVALID_INPUT,
            _ => crate::basics::diag::EXIT_INFRA,
        }
    }

    fn io(context: impl Into<String>, source: io::Error) -> Self {
        if is_closed(&source) {
            LinkError::Closed
        } else {
            LinkError::Io {
                context: context.into(),
                source,
            }
        }
    }
}

fn is_closed(e: &io::Error) -> bool {
    use io::ErrorKind::*;
    matches!(
        e.kind(),
        BrokenPipe | ConnectionReset | ConnectionAborted | UnexpectedEof | NotConnected
    ) || e.raw_os_error() == Some(5) // EIO: the other end of a pty hung up
}

fn is_timeout(e: &io::Error) -> bool {
    matches!(
        e.kind(),
        io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut | io::ErrorKind::Interrupted
    )
}

/// Where the autopilot is and how to reach it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LinkSpec {
    /// A serial device; the path is used as is (it may contain ':').
    Serial { path: String, baud: u32 },
    /// Listen on `addr` and accept one connection (the PX4 SITL arrangement).
    TcpListen { addr: SocketAddr },
    /// Connect to a listening autopilot.
    TcpConnect { addr: SocketAddr },
    /// Bind `bind`; send to `peer`, or to whoever sent the first datagram when `None`.
    Udp {
        bind: SocketAddr,
        peer: Option<SocketAddr>,
    },
}

impl LinkSpec {
    /// The TCP server PX4 SITL instance `instance` connects to (all interfaces, 4560 + i).
    pub fn sitl(instance: u16) -> Self {
        LinkSpec::TcpListen {
            addr: SocketAddr::from(([0, 0, 0, 0], SITL_BASE_PORT.saturating_add(instance))),
        }
    }

    /// A serial device at the default HITL baud rate.
    pub fn serial(path: impl Into<String>) -> Self {
        LinkSpec::Serial {
            path: path.into(),
            baud: DEFAULT_SERIAL_BAUD,
        }
    }
}

impl fmt::Display for LinkSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LinkSpec::Serial { path, baud } => write!(f, "serial:{path}@{baud}"),
            LinkSpec::TcpListen { addr } => write!(f, "tcp-listen:{addr}"),
            LinkSpec::TcpConnect { addr } => write!(f, "tcp:{addr}"),
            LinkSpec::Udp { bind, peer: None } => write!(f, "udp-listen:{bind}"),
            LinkSpec::Udp {
                bind,
                peer: Some(p),
            } => write!(f, "udp:{p}@{bind}"),
        }
    }
}

impl FromStr for LinkSpec {
    type Err = LinkError;

    /// `serial:PATH[@BAUD]`, `tcp-listen:HOST:PORT` (alias `tcpin:`), `tcp:HOST:PORT` (alias
    /// `tcpout:`), `udp-listen:HOST:PORT`, `udp:HOST:PORT[@BIND_HOST:PORT]`, `sitl:INSTANCE`.
    fn from_str(s: &str) -> Result<Self, LinkError> {
        let bad = |reason: &str| LinkError::InvalidSpec {
            spec: s.to_string(),
            reason: reason.to_string(),
        };
        let (scheme, rest) = s.split_once(':').ok_or_else(|| {
            bad("expected SCHEME:ADDRESS (serial, tcp, tcp-listen, udp, udp-listen, sitl)")
        })?;
        let addr = |text: &str| -> Result<SocketAddr, LinkError> {
            text.to_socket_addrs()
                .ok()
                .and_then(|mut it| it.next())
                .ok_or_else(|| bad("expected HOST:PORT"))
        };
        match scheme {
            "serial" => {
                let (path, baud) = match rest.rsplit_once('@') {
                    Some((p, b)) if !b.is_empty() && b.bytes().all(|c| c.is_ascii_digit()) => {
                        (p, b.parse().map_err(|_| bad("baud rate out of range"))?)
                    }
                    _ => (rest, DEFAULT_SERIAL_BAUD),
                };
                if path.is_empty() {
                    return Err(bad("expected a device path after `serial:`"));
                }
                Ok(LinkSpec::Serial {
                    path: path.to_string(),
                    baud,
                })
            }
            "tcp-listen" | "tcpin" => Ok(LinkSpec::TcpListen { addr: addr(rest)? }),
            "tcp" | "tcpout" => Ok(LinkSpec::TcpConnect { addr: addr(rest)? }),
            "udp-listen" | "udpin" => Ok(LinkSpec::Udp {
                bind: addr(rest)?,
                peer: None,
            }),
            "udp" | "udpout" => {
                let (peer, bind) = match rest.split_once('@') {
                    Some((p, b)) => (addr(p)?, addr(b)?),
                    None => (addr(rest)?, SocketAddr::from(([0, 0, 0, 0], 0))),
                };
                Ok(LinkSpec::Udp {
                    bind,
                    peer: Some(peer),
                })
            }
            "sitl" => match rest.parse::<u16>() {
                Ok(i) if i < crate::campaign::px4_sitl::PX4_MAX_INSTANCES => Ok(LinkSpec::sitl(i)),
                _ => Err(bad(
                    "expected a PX4 SITL instance number, 0 … 249 (PX4's port scheme)",
                )),
            },
            _ => Err(bad("unknown scheme")),
        }
    }
}

/// Time-outs of the link itself.
#[derive(Debug, Clone, Copy)]
pub struct LinkOptions {
    /// Longest wait to accept or establish the connection.
    pub connect_timeout: Duration,
    /// Granularity of blocking reads; a read that times out is retried.
    pub read_poll: Duration,
    /// Longest a single write may block (serial flow control, full socket buffer).
    pub write_timeout: Duration,
    /// System and component id we send as.
    pub system_id: u8,
    pub component_id: u8,
}

impl Default for LinkOptions {
    fn default() -> Self {
        LinkOptions {
            connect_timeout: Duration::from_secs(30),
            read_poll: Duration::from_millis(20),
            write_timeout: Duration::from_secs(1),
            system_id: 255,
            component_id: 190, // MAV_COMP_ID_MISSIONPLANNER: a ground station
        }
    }
}

enum Stream {
    Tcp(TcpStream),
    Serial(serialport::TTYPort),
    Udp {
        socket: UdpSocket,
        peer: Arc<Mutex<Option<SocketAddr>>>,
    },
}

impl Stream {
    fn try_clone(&self) -> io::Result<Stream> {
        Ok(match self {
            Stream::Tcp(s) => Stream::Tcp(s.try_clone()?),
            Stream::Serial(p) => Stream::Serial(p.try_clone_native().map_err(io::Error::from)?),
            Stream::Udp { socket, peer } => Stream::Udp {
                socket: socket.try_clone()?,
                peer: Arc::clone(peer),
            },
        })
    }

    fn read_some(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        match self {
            Stream::Tcp(s) => s.read(buf),
            Stream::Serial(p) => p.read(buf),
            Stream::Udp { socket, peer } => {
                let (n, from) = socket.recv_from(buf)?;
                if let Ok(mut p) = peer.lock()
                    && p.is_none()
                {
                    *p = Some(from);
                }
                // A zero-length datagram is not an end of stream.
                if n == 0 {
                    return Err(io::ErrorKind::WouldBlock.into());
                }
                Ok(n)
            }
        }
    }

    fn write_frame(&mut self, bytes: &[u8]) -> io::Result<()> {
        match self {
            Stream::Tcp(s) => s.write_all(bytes),
            Stream::Serial(p) => p.write_all(bytes),
            Stream::Udp { socket, peer } => {
                let to = peer.lock().ok().and_then(|p| *p).ok_or_else(|| {
                    io::Error::new(
                        io::ErrorKind::NotConnected,
                        "no UDP peer yet (nothing received)",
                    )
                })?;
                socket.send_to(bytes, to).map(|_| ())
            }
        }
    }
}

/// The receiving half: frames out of the byte stream, with time-outs.
pub struct LinkReader {
    stream: Stream,
    decoder: FrameDecoder,
    buf: Box<[u8]>,
}

/// The sending half: numbers and writes MAVLink 2 frames.
pub struct LinkWriter {
    stream: Stream,
    write_timeout: Duration,
    encoder: FrameEncoder,
    bytes_sent: u64,
    frames_sent: u64,
}

/// Closes the connection from any thread (so a blocked reader returns promptly).
#[derive(Debug)]
pub struct LinkCloser {
    tcp: Option<TcpStream>,
}

impl LinkCloser {
    /// Stop sending (TCP: the peer reads everything sent, then end of stream) but keep
    /// receiving. Returns whether the link has such a half-close (TCP only): a caller that
    /// then reads until the peer hangs up never closes with unread data, which would make
    /// the system reset the connection and destroy frames the peer has not read yet.
    pub fn finish_sending(&self) -> bool {
        match &self.tcp {
            Some(s) => s.shutdown(Shutdown::Write).is_ok(),
            None => false,
        }
    }

    /// Shut the connection down; the peer sees end of stream.
    pub fn close(&self) {
        if let Some(s) = &self.tcp {
            let _ = s.shutdown(Shutdown::Both);
        }
    }
}

/// Open the link described by `spec`: accept or connect, configure, split.
pub fn open(
    spec: &LinkSpec,
    opts: &LinkOptions,
) -> Result<(LinkReader, LinkWriter, LinkCloser), LinkError> {
    let stream = match spec {
        LinkSpec::Serial { path, baud } => {
            // Built directly (not from a URL) so a path containing ':' is used verbatim.
            let port = serialport::new(path.as_str(), *baud)
                .timeout(opts.read_poll)
                .open_native()
                .map_err(|e| LinkError::io(format!("open serial {path}"), e.into()))?;
            Stream::Serial(port)
        }
        LinkSpec::TcpListen { addr } => {
            let listener = TcpListener::bind(addr)
                .map_err(|e| LinkError::io(format!("listen on {addr}"), e))?;
            Stream::Tcp(accept_within(&listener, opts.connect_timeout)?)
        }
        LinkSpec::TcpConnect { addr } => Stream::Tcp(connect_within(addr, opts.connect_timeout)?),
        LinkSpec::Udp { bind, peer } => {
            let socket =
                UdpSocket::bind(bind).map_err(|e| LinkError::io(format!("bind {bind}"), e))?;
            Stream::Udp {
                socket,
                peer: Arc::new(Mutex::new(*peer)),
            }
        }
    };
    from_stream(stream, opts)
}

/// Wrap a serial port that is already open (e.g. one end of [`serialport::TTYPort::pair`]).
pub fn from_serial_port(
    port: serialport::TTYPort,
    opts: &LinkOptions,
) -> Result<(LinkReader, LinkWriter, LinkCloser), LinkError> {
    from_stream(Stream::Serial(port), opts)
}

/// Wrap a TCP connection that is already established.
pub fn from_tcp(
    stream: TcpStream,
    opts: &LinkOptions,
) -> Result<(LinkReader, LinkWriter, LinkCloser), LinkError> {
    from_stream(Stream::Tcp(stream), opts)
}

/// Wrap a UDP socket that is already bound (bind port 0 and hand the socket over: the port is
/// never released and re-bound); replies go to `peer`, or to the first sender when `None`.
pub fn from_udp(
    socket: UdpSocket,
    peer: Option<SocketAddr>,
    opts: &LinkOptions,
) -> Result<(LinkReader, LinkWriter, LinkCloser), LinkError> {
    from_stream(
        Stream::Udp {
            socket,
            peer: Arc::new(Mutex::new(peer)),
        },
        opts,
    )
}

/// Connect to `addr`, retrying refused attempts (an autopilot still starting up) until
/// `timeout` has passed.
pub fn connect_within(addr: &SocketAddr, timeout: Duration) -> Result<TcpStream, LinkError> {
    let deadline = Instant::now() + timeout;
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        let timed_out = LinkError::Timeout {
            waiting_for: "the TCP connection",
            after: timeout,
        };
        if left.is_zero() {
            return Err(timed_out);
        }
        match TcpStream::connect_timeout(addr, left) {
            Ok(s) => return Ok(s),
            Err(e) if e.kind() == io::ErrorKind::ConnectionRefused => {
                std::thread::sleep(Duration::from_millis(50).min(left));
            }
            Err(e) if is_timeout(&e) => return Err(timed_out),
            Err(e) => return Err(LinkError::io(format!("connect to {addr}"), e)),
        }
    }
}

/// Bind a loopback port chosen by the system, once, and return the listener with its address:
/// the caller hands the bound listener on (never a port number to bind again later).
pub fn bind_loopback() -> Result<(TcpListener, std::net::SocketAddr), LinkError> {
    let listener = TcpListener::bind("127.0.0.1:0").map_err(|e| LinkError::Io {
        context: "bind a loopback port".into(),
        source: e,
    })?;
    let addr = listener.local_addr().map_err(|e| LinkError::Io {
        context: "read the loopback port".into(),
        source: e,
    })?;
    Ok((listener, addr))
}

/// Accept one connection on `listener`, giving up after `timeout`.
pub fn accept_within(listener: &TcpListener, timeout: Duration) -> Result<TcpStream, LinkError> {
    let ctx = |e| LinkError::io("accept the autopilot's connection", e);
    listener.set_nonblocking(true).map_err(ctx)?;
    let deadline = Instant::now() + timeout;
    loop {
        match listener.accept() {
            Ok((s, _)) => {
                s.set_nonblocking(false).map_err(ctx)?;
                return Ok(s);
            }
            Err(e) if is_timeout(&e) => {
                if Instant::now() >= deadline {
                    return Err(LinkError::Timeout {
                        waiting_for: "the autopilot to connect",
                        after: timeout,
                    });
                }
                std::thread::sleep(Duration::from_millis(2));
            }
            Err(e) => return Err(ctx(e)),
        }
    }
}

/// Receive buffer asked for on UDP links, bytes. PX4 SITL in lockstep runs several times
/// faster than real time and streams its ground-station telemetry on its own (simulated)
/// clock, so bursts of hundreds of datagrams arrive while the lockstep loop is busy; Linux's
/// default (net.core.rmem_default, 208 KiB, a few hundred small datagrams once the kernel's
/// per-datagram overhead is counted) was seen to overflow (RcvbufErrors), losing PX4's
/// STATUSTEXT and ACKs. The kernel caps the request at net.core.rmem_max.
pub const UDP_RECEIVE_BUFFER_BYTES: usize = 4 << 20;

/// Ask for a receive buffer of `bytes` on `socket` (SO_RCVBUF). Best effort: a kernel that
/// refuses or caps it leaves the link working as before, so the result is not an error.
fn request_receive_buffer(socket: &UdpSocket, bytes: usize) {
    #[cfg(unix)]
    {
        use std::os::fd::AsRawFd;
        let v = libc::c_int::try_from(bytes).unwrap_or(libc::c_int::MAX);
        // SAFETY: a valid open socket descriptor, a pointer to a c_int that outlives the
        // call and its exact size, as setsockopt(2) requires.
        unsafe {
            libc::setsockopt(
                socket.as_raw_fd(),
                libc::SOL_SOCKET,
                libc::SO_RCVBUF,
                (&v as *const libc::c_int).cast(),
                std::mem::size_of::<libc::c_int>() as libc::socklen_t,
            );
        }
    }
    #[cfg(not(unix))]
    let _ = (socket, bytes);
}

/// The receive buffer the kernel gave `socket`, bytes (SO_RCVBUF as read back: Linux reports
/// twice the usable size it granted), or `None` where it cannot be read.
pub fn receive_buffer_bytes(socket: &UdpSocket) -> Option<usize> {
    #[cfg(unix)]
    {
        use std::os::fd::AsRawFd;
        let mut v: libc::c_int = 0;
        let mut len = std::mem::size_of::<libc::c_int>() as libc::socklen_t;
        // SAFETY: as in request_receive_buffer; `len` holds the buffer's size and is updated.
        let rc = unsafe {
            libc::getsockopt(
                socket.as_raw_fd(),
                libc::SOL_SOCKET,
                libc::SO_RCVBUF,
                (&mut v as *mut libc::c_int).cast(),
                &mut len,
            )
        };
        (rc == 0).then(|| usize::try_from(v).ok()).flatten()
    }
    #[cfg(not(unix))]
    {
        let _ = socket;
        None
    }
}

fn from_stream(
    stream: Stream,
    opts: &LinkOptions,
) -> Result<(LinkReader, LinkWriter, LinkCloser), LinkError> {
    let ctx = |e| LinkError::io("configure the link", e);
    let mut tcp = None;
    match &stream {
        Stream::Tcp(s) => {
            // Without TCP_NODELAY every lockstep round trip waits for Nagle's delayed ACK.
            s.set_nodelay(true).map_err(ctx)?;
            s.set_read_timeout(Some(opts.read_poll)).map_err(ctx)?;
            s.set_write_timeout(Some(opts.write_timeout)).map_err(ctx)?;
            tcp = Some(s.try_clone().map_err(ctx)?);
        }
        Stream::Udp { socket, .. } => {
            request_receive_buffer(socket, UDP_RECEIVE_BUFFER_BYTES);
            socket.set_read_timeout(Some(opts.read_poll)).map_err(ctx)?;
            socket
                .set_write_timeout(Some(opts.write_timeout))
                .map_err(ctx)?;
        }
        Stream::Serial(_) => {}
    }
    let mut write_stream = stream.try_clone().map_err(ctx)?;
    if let Stream::Serial(p) = &mut write_stream {
        p.set_timeout(opts.write_timeout)
            .map_err(|e| ctx(e.into()))?;
    }
    let reader = LinkReader {
        stream,
        decoder: FrameDecoder::new(),
        buf: vec![0u8; 16 * 1024].into_boxed_slice(),
    };
    let writer = LinkWriter {
        stream: write_stream,
        write_timeout: opts.write_timeout,
        encoder: FrameEncoder::new(opts.system_id, opts.component_id),
        bytes_sent: 0,
        frames_sent: 0,
    };
    Ok((reader, writer, LinkCloser { tcp }))
}

impl LinkReader {
    /// Decoder counters (frames, skipped bytes, CRC errors, unknown messages).
    pub fn stats(&self) -> DecodeStats {
        self.decoder.stats()
    }

    /// Next frame, or `None` when one poll interval passed without a complete frame.
    pub fn poll(&mut self) -> Result<Option<Frame>, LinkError> {
        if let Some(f) = self.decoder.next_frame() {
            return Ok(Some(f));
        }
        match self.stream.read_some(&mut self.buf) {
            Ok(0) => Err(LinkError::Closed),
            Ok(n) => {
                self.decoder.push(&self.buf[..n]);
                Ok(self.decoder.next_frame())
            }
            // Quiet for one poll interval: a candidate still incomplete may be noise.
            Err(e) if is_timeout(&e) => Ok(self.decoder.next_frame_when_idle()),
            Err(e) => Err(LinkError::io("read from the link", e)),
        }
    }

    /// Next frame, waiting at most `timeout`.
    pub fn recv(
        &mut self,
        timeout: Duration,
        waiting_for: &'static str,
    ) -> Result<Frame, LinkError> {
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(f) = self.poll()? {
                return Ok(f);
            }
            if Instant::now() >= deadline {
                return Err(LinkError::Timeout {
                    waiting_for,
                    after: timeout,
                });
            }
        }
    }
}

impl LinkWriter {
    /// Send one message as a MAVLink 2 frame.
    pub fn send(&mut self, msg: &MavMessage) -> Result<(), LinkError> {
        let bytes = self.encoder.encode(msg);
        let n = bytes.len() as u64;
        match self.stream.write_frame(bytes) {
            Ok(()) => {
                self.bytes_sent += n;
                self.frames_sent += 1;
                Ok(())
            }
            Err(e) if is_timeout(&e) => Err(LinkError::Timeout {
                waiting_for: "the link to accept a write",
                after: self.write_timeout,
            }),
            Err(e) => Err(LinkError::io("write to the link", e)),
        }
    }

    /// Send raw bytes (for fault injection in tests: noise on the wire).
    pub fn send_raw(&mut self, bytes: &[u8]) -> Result<(), LinkError> {
        self.stream
            .write_frame(bytes)
            .map_err(|e| LinkError::io("write to the link", e))?;
        self.bytes_sent += bytes.len() as u64;
        Ok(())
    }

    /// Frames and bytes written so far.
    pub fn sent(&self) -> (u64, u64) {
        (self.frames_sent, self.bytes_sent)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_udp_link_asks_for_a_larger_receive_buffer_than_the_default() {
        let fresh = UdpSocket::bind("127.0.0.1:0").unwrap();
        let default = receive_buffer_bytes(&fresh).expect("SO_RCVBUF readable");
        let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
        let probe = socket.try_clone().unwrap();
        let _link = from_udp(socket, None, &LinkOptions::default()).unwrap();
        let got = receive_buffer_bytes(&probe).expect("SO_RCVBUF readable");
        // Linux grants min(request, net.core.rmem_max) and reports twice that.
        let cap = std::fs::read_to_string("/proc/sys/net/core/rmem_max")
            .ok()
            .and_then(|t| t.trim().parse::<usize>().ok());
        match cap {
            Some(max) => assert_eq!(got, 2 * UDP_RECEIVE_BUFFER_BYTES.min(max), "{default}"),
            None => assert!(got >= default),
        }
        if cap.is_some_and(|max| 2 * max > default) {
            assert!(got > default, "{got} vs default {default}");
        }
    }

    #[test]
    fn serial_paths_may_contain_colons_and_take_an_optional_baud() {
        let s: LinkSpec = "serial:/dev/serial/by-id/usb-PX4:FMU:v6X-if00@57600"
            .parse()
            .unwrap();
        assert_eq!(
            s,
            LinkSpec::Serial {
                path: "/dev/serial/by-id/usb-PX4:FMU:v6X-if00".into(),
                baud: 57600
            }
        );
        let s: LinkSpec = "serial:/dev/ttyACM0".parse().unwrap();
        assert_eq!(s, LinkSpec::serial("/dev/ttyACM0"));
    }

    #[test]
    fn sitl_instance_maps_to_port_4560_plus_instance() {
        let s: LinkSpec = "sitl:2".parse().unwrap();
        assert_eq!(
            s,
            LinkSpec::TcpListen {
                addr: "0.0.0.0:4562".parse().unwrap()
            }
        );
    }

    #[test]
    fn malformed_specs_are_invalid_input() {
        for bad in [
            "",
            "tcp",
            "tcp:nohost",
            "carrier-pigeon:1",
            "serial:",
            "sitl:x",
        ] {
            let e = bad.parse::<LinkSpec>().unwrap_err();
            assert_eq!(
                e.exit_code(),
                crate::basics::diag::EXIT_INVALID_INPUT,
                "{bad}"
            );
        }
    }

    #[test]
    fn udp_spec_names_the_peer_and_optionally_the_bind_address() {
        let s: LinkSpec = "udp:127.0.0.1:14560@127.0.0.1:14561".parse().unwrap();
        assert_eq!(
            s,
            LinkSpec::Udp {
                bind: "127.0.0.1:14561".parse().unwrap(),
                peer: Some("127.0.0.1:14560".parse().unwrap())
            }
        );
        assert_eq!(s.to_string(), "udp:127.0.0.1:14560@127.0.0.1:14561");
    }

    #[test]
    fn connecting_to_a_closed_port_gives_up_with_a_timeout_error() {
        // The port stays ours (listening on 127.0.0.1, which also keeps wildcard binds off
        // it) for the whole test; nobody listens on 127.0.0.2, so every attempt is refused.
        let held = TcpListener::bind("127.0.0.1:0").unwrap();
        let port = held.local_addr().unwrap().port();
        let closed = SocketAddr::from(([127, 0, 0, 2], port));
        let e = connect_within(&closed, Duration::from_millis(120)).unwrap_err();
        assert!(matches!(e, LinkError::Timeout { .. }), "{e}");
    }

    #[test]
    fn accept_gives_up_with_a_timeout_error() {
        let l = TcpListener::bind("127.0.0.1:0").unwrap();
        let e = accept_within(&l, Duration::from_millis(30)).unwrap_err();
        assert!(matches!(e, LinkError::Timeout { .. }), "{e}");
    }
}
