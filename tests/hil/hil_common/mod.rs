//! Helpers shared by the `hil_*` integration tests: the pymavlink peer process, loopback
//! rigs, and bounded waits (no test may hang).
#![allow(dead_code)]

use rflysat::hil::connection::{self, CommandPort, SimPort};
use rflysat::hil::link::{self, LinkOptions};
use rflysat::hil::sim_plant::origin_of;
use rflysat::hil::{DriverConfig, HilDriver, Pacing};
use rflysat::sim::Simulator;
use serde_json::Value;
use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

pub const PEER: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/peers/px4_peer.py");

/// Whether python3 with pymavlink and pyserial is installed; prints why a test skips if not.
pub fn python_peer_available(test: &str) -> bool {
    let ok = Command::new("python3")
        .args(["-c", "import pymavlink, serial"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .map(|s| s.success())
        .unwrap_or(false);
    if !ok {
        println!("{test}: skipped, python3 with pymavlink + pyserial is not installed");
    }
    ok
}

/// The pymavlink autopilot running as a child process.
pub struct Peer {
    child: Child,
    pub out: PathBuf,
    _dir: tempfile::TempDir,
}

impl Peer {
    /// Start the peer with `args` (transport and behaviour, after the defaults so a test can
    /// override them); its report goes to a temp file. The peer ends when the link closes; its
    /// idle exit (5 s without input) and life limit (120 s) only bound a test gone wrong, and are
    /// long enough that a loaded machine pausing the test does not end a healthy link.
    pub fn spawn(args: &[&str]) -> Peer {
        let dir = tempfile::tempdir().expect("temp dir");
        let out = dir.path().join("peer.json");
        let child = Command::new("python3")
            .arg(PEER)
            .arg("--idle-exit")
            .arg("5")
            .arg("--max-seconds")
            .arg("120")
            .args(args)
            .arg("--out")
            .arg(&out)
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("start python3 peer");
        Peer {
            child,
            out,
            _dir: dir,
        }
    }

    pub fn dir(&self) -> &Path {
        self._dir.path()
    }

    /// Wait (bounded) for the peer to exit and read its JSON report.
    pub fn finish(mut self) -> Value {
        let deadline = Instant::now() + Duration::from_secs(15);
        loop {
            if let Ok(Some(_)) = self.child.try_wait() {
                break;
            }
            if Instant::now() > deadline {
                let _ = self.child.kill();
                let _ = self.child.wait();
                panic!("python peer did not exit in time");
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let text = std::fs::read_to_string(&self.out).expect("peer report written");
        serde_json::from_str(&text).expect("peer report is JSON")
    }
}

impl Drop for Peer {
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// A lockstep driver configuration that waits for every reply (step, pre-roll and watchdog
/// 30 s), for the tests that count replies exactly: on a loaded machine a peer may take longer
/// than the default 200 ms step wait, and a stepped-over reply is not what those tests are about.
pub fn patient_lockstep() -> DriverConfig {
    let patience = Duration::from_secs(30);
    DriverConfig {
        pacing: Pacing::Lockstep,
        reply_timeout: patience,
        step_timeout: patience,
        preroll_wait: patience,
        heartbeat_timeout: Duration::from_secs(10),
        ..DriverConfig::default()
    }
}

/// Link options with short time-outs for tests.
pub fn test_options() -> LinkOptions {
    LinkOptions {
        connect_timeout: Duration::from_secs(10),
        read_poll: Duration::from_millis(10),
        ..LinkOptions::default()
    }
}

/// The simulator side of a lockstep rig: accept the autopilot that connects to `listener`
/// (within 10 s), start the connection and a lockstep driver for `sim`, and wait for the
/// autopilot's HEARTBEAT. Returns the driver and the command port.
pub fn accept_lockstep(listener: &TcpListener, sim: &Simulator) -> (HilDriver, CommandPort) {
    let stream = link::accept_within(listener, Duration::from_secs(10)).expect("accept");
    let opts = LinkOptions {
        read_poll: Duration::from_millis(10),
        ..LinkOptions::default()
    };
    let (r, w, c) = link::from_tcp(stream, &opts).expect("link");
    let (port, cmd) = connection::start(r, w, c);
    let d = HilDriver::new(
        port,
        DriverConfig {
            pacing: Pacing::Lockstep,
            motor_count: sim.motor_count(),
            origin: origin_of(sim),
            heartbeat_timeout: Duration::from_secs(10),
            ..DriverConfig::default()
        },
    );
    d.wait_for_autopilot().expect("heartbeat");
    (d, cmd)
}

/// Listen on a loopback port, start the peer against it, accept, start the connection.
pub fn tcp_rig(peer_args: &[&str]) -> (SimPort, CommandPort, Peer) {
    let listener = TcpListener::bind("127.0.0.1:0").expect("bind loopback");
    let addr = listener.local_addr().expect("local addr").to_string();
    let mut args = vec!["--tcp", addr.as_str()];
    args.extend_from_slice(peer_args);
    let peer = Peer::spawn(&args);
    let stream = link::accept_within(&listener, Duration::from_secs(10)).expect("peer connects");
    let (r, w, c) = link::from_tcp(stream, &test_options()).expect("configure link");
    let (sim, cmd) = connection::start(r, w, c);
    (sim, cmd, peer)
}

pub fn u64s(v: &Value) -> Vec<u64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_u64().expect("unsigned"))
        .collect()
}

pub fn f(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("number {key} in {v}"))
}

/// rflysat's built-in autopilot behind a HIL link, connecting to a rig listening on `addr`
/// (the emulated rig, in a thread). Stop it with [`Emulator::finish`].
pub struct Emulator {
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
    thread: std::thread::JoinHandle<
        Result<rflysat::hil::emulator::EmulatorReport, rflysat::hil::LinkError>,
    >,
}

impl Emulator {
    /// Connect to `addr` within `connect_timeout` and serve the HIL protocol with `cfg`.
    pub fn spawn(
        addr: std::net::SocketAddr,
        cfg: rflysat::hil::emulator::EmulatorConfig,
        connect_timeout: Duration,
    ) -> Emulator {
        let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        let thread = {
            let stop = std::sync::Arc::clone(&stop);
            std::thread::spawn(move || {
                let opts = LinkOptions {
                    read_poll: Duration::from_millis(10),
                    connect_timeout,
                    system_id: 1,
                    component_id: 1,
                    ..LinkOptions::default()
                };
                let (r, w, _c) = link::open(&rflysat::hil::LinkSpec::TcpConnect { addr }, &opts)?;
                rflysat::hil::emulator::serve(r, w, &cfg, &stop)
            })
        };
        Emulator { stop, thread }
    }

    /// Stop serving and return what the emulator saw.
    pub fn finish(self) -> Result<rflysat::hil::emulator::EmulatorReport, rflysat::hil::LinkError> {
        self.stop.store(true, std::sync::atomic::Ordering::SeqCst);
        self.thread.join().expect("emulator thread")
    }
}
