//! The one allocator of PX4 SITL instances across processes (`rflysat::hil::px4_instances`):
//! an instance another process holds is never claimed, and a run waits for it; an instance
//! the process that starts `rflysat run` holds is handed over. Flown on a "PX4" that exits at
//! once (every attempt a rig error), so no real PX4 is needed.

use crate::px4_common::broken_px4_tree;
use rflysat::hil::px4_instances::{self, lock_path};
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;

const BIN: &str = env!("CARGO_BIN_EXE_rflysat");
/// No-hang watchdog for each wait below (generous: the machine is shared).
const WATCHDOG: Duration = Duration::from_secs(120);

fn campaign(dir: &Path, instance: u16) -> PathBuf {
    let y = format!(
        "name: instance lock test\nid: instance-lock\n\
         defaults: {{mode: hil, seed: 1, max_time_s: 10}}\n\
         frames: [rflysim-quadx-default]\n\
         sequences:\n  hover:\n    - arm\n    - takeoff: {{alt_m: 2}}\n\
         cases:\n  - {{id: H, frame: rflysim-quadx-default, faults: [], sequence: hover}}\n\
         rigs:\n  - {{name: px4-{instance}, transport: tcp, address: \"127.0.0.1:{}\", autopilot: px4, connect_timeout_s: 5}}\n",
        4560 + u32::from(instance)
    );
    let p = dir.join(format!("campaign-{instance}.yaml"));
    std::fs::write(&p, y).expect("write campaign");
    p
}

/// `rflysat run` (not quiet: its notices are on stderr), stderr lines into a channel.
fn start(c: &Path, out: &Path, px4: &Path) -> (Child, mpsc::Receiver<String>) {
    let mut child = Command::new(BIN)
        .arg("run")
        .arg(c)
        .arg("--out")
        .arg(out)
        .arg("--px4")
        .arg(px4)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start rflysat");
    let err = child.stderr.take().expect("stderr");
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for l in BufReader::new(err).lines().map_while(Result::ok) {
            if tx.send(l).is_err() {
                break;
            }
        }
    });
    (child, rx)
}

/// Wait (under the watchdog) for the run to end: its exit code and all its stderr lines.
fn finish(
    mut child: Child,
    lines: &mpsc::Receiver<String>,
    mut seen: Vec<String>,
) -> (i32, String) {
    loop {
        match lines.recv_timeout(WATCHDOG) {
            Ok(l) => seen.push(l),
            Err(mpsc::RecvTimeoutError::Disconnected) => break,
            Err(mpsc::RecvTimeoutError::Timeout) => {
                let _ = child.kill();
                panic!("rflysat run did not end:\n{}", seen.join("\n"));
            }
        }
    }
    let code = child.wait().expect("wait").code().unwrap_or(-1);
    (code, seen.join("\n"))
}

#[test]
fn an_instance_held_by_this_process_is_handed_to_the_run_it_starts() {
    let dir = tempfile::tempdir().unwrap();
    let px4 = broken_px4_tree(dir.path());
    let held = px4_instances::claim_free(1).expect("a free instance");
    let i = held[0].number();
    let (child, lines) = start(&campaign(dir.path(), i), &dir.path().join("out"), &px4);
    let (code, err) = finish(child, &lines, Vec::new());
    // It flew (a rig error: that PX4 exits at once) without waiting for the instance.
    assert_eq!(code, 3, "{err}");
    assert!(!err.contains("in use by another process"), "{err}");
    assert!(err.contains("rig error"), "{err}");
    drop(held);
}

#[test]
fn an_instance_another_process_holds_is_never_claimed_and_the_run_waits_for_it() {
    let dir = tempfile::tempdir().unwrap();
    let px4 = broken_px4_tree(dir.path());
    // A free instance, then held by another process (python3's flock on the same lock file).
    let i = px4_instances::claim_free(1).expect("a free instance")[0].number();
    let mut holder = Command::new("python3")
        .arg("-c")
        .arg(
            "import fcntl, sys\n\
             f = open(sys.argv[1], 'a')\n\
             fcntl.flock(f, fcntl.LOCK_EX)\n\
             print('held', flush=True)\n\
             sys.stdin.read()\n",
        )
        .arg(lock_path(i))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .expect("python3");
    let mut said = String::new();
    BufReader::new(holder.stdout.take().unwrap())
        .read_line(&mut said)
        .expect("holder's line");
    assert_eq!(said.trim(), "held");
    // Not claimable here while another process holds it.
    assert!(px4_instances::try_claim(i).unwrap().is_none());
    let (child, lines) = start(&campaign(dir.path(), i), &dir.path().join("out"), &px4);
    let mut seen = Vec::new();
    loop {
        let l = lines
            .recv_timeout(WATCHDOG)
            .unwrap_or_else(|e| panic!("no waiting notice ({e:?}):\n{}", seen.join("\n")));
        let waiting = l.contains(&format!(
            "PX4 SITL instance {i} is in use by another process"
        ));
        seen.push(l);
        if waiting {
            break;
        }
    }
    // The holder lets go: the run takes the instance and flies.
    holder.stdin.take().unwrap().write_all(b"done").unwrap();
    holder.wait().expect("holder exits");
    let (code, err) = finish(child, &lines, seen);
    assert_eq!(code, 3, "{err}");
    assert!(err.contains("rig error"), "{err}");
}
