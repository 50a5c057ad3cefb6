//! Starting PX4 SITL for a rig: a PX4 SITL tree (`bin/px4` + `etc/`, as in a PX4 build's
//! `build/px4_sitl_default` or the prebuilt `shared/px4-sitl`) run as instance `i` in a fresh
//! working directory per attempt, its console captured, stopped and reaped when the attempt
//! ends (also on a panic: [`Px4Process`] kills on drop), its ULog and console kept.
//!
//! Where the tree comes from, first match wins: `rflysat run --px4 DIR`, the rig's
//! `px4_dir`, the environment variable [`PX4_ENV`].

use std::fs::File;
use std::io::{self, Read, Seek, SeekFrom};
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// Environment variable naming a PX4 SITL tree.
pub const PX4_ENV: &str = "RFLYSAT_PX4";
/// The airframe rflysat flies PX4 as: `none_iris` (10016), a quadrotor X with no simulator
/// of its own, which connects to the simulator on TCP 4560 + instance.
pub const PX4_AIRFRAME: &str = "10016";
/// PX4's MAVLink links for a rflysat flight, in place of PX4's own `px4-rc.mavlink`: only the
/// ground-station link rflysat talks to (UDP 18570 + instance, remote 14550 as PX4 sets it,
/// with the stream rates PX4 SITL gives it). PX4's start-up script sources `px4-rc.mavlink`
/// through `PATH`, its own `etc/init.d-posix` last, so a file of that name in a directory put
/// first on PX4's `PATH` replaces it. The offboard-API (UDP 14580 + i), payload (14280 + i) and
/// gimbal (13030 + i) links are not started: nothing listens to them in a test, yet each runs
/// two threads that the lockstep clock wakes. Measured on the 40 s `px4-sitl.yaml` hover: PX4
/// used 4.46 CPU-s instead of 4.97 (its simulator thread signalled about 23 waiting threads per
/// sensor message), and an instance binds two UDP ports instead of five.
const MAVLINK_LINKS: &str = "\
#!/bin/sh
# Written by rflysat for this flight: PX4's ground-station link only.
udp_gcs_port_local=$((18570+px4_instance))
mavlink start -x -u $udp_gcs_port_local -r 4000000 -f
mavlink stream -r 50 -s POSITION_TARGET_LOCAL_NED -u $udp_gcs_port_local
mavlink stream -r 50 -s LOCAL_POSITION_NED -u $udp_gcs_port_local
mavlink stream -r 50 -s GLOBAL_POSITION_INT -u $udp_gcs_port_local
mavlink stream -r 50 -s ATTITUDE -u $udp_gcs_port_local
mavlink stream -r 50 -s ATTITUDE_QUATERNION -u $udp_gcs_port_local
mavlink stream -r 50 -s ATTITUDE_TARGET -u $udp_gcs_port_local
mavlink stream -r 50 -s SERVO_OUTPUT_RAW_0 -u $udp_gcs_port_local
mavlink stream -r 20 -s RC_CHANNELS -u $udp_gcs_port_local
mavlink stream -r 10 -s OPTICAL_FLOW_RAD -u $udp_gcs_port_local
";

/// How long PX4 gets to exit after SIGTERM before it is killed.
const STOP_GRACE: Duration = Duration::from_secs(3);

/// How to point rflysat at a PX4 build (the text of the "not found" error).
pub const HOW_TO_POINT: &str = "give a PX4 SITL tree (a directory with bin/px4 and etc/, e.g. \
    PX4-Autopilot/build/px4_sitl_default): `rflysat run CAMPAIGN --px4 DIR`, or `px4_dir: DIR` \
    on the rig, or the environment variable RFLYSAT_PX4=DIR; or set `external: true` on the rig \
    to connect to a PX4 you start yourself";

/// A PX4 SITL tree that looks runnable.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Px4Tree {
    pub root: PathBuf,
}

impl Px4Tree {
    /// Check that `dir` holds `bin/px4` and `etc/init.d-posix/rcS`.
    pub fn open(dir: &Path) -> Result<Px4Tree, String> {
        let root = dir
            .canonicalize()
            .map_err(|e| format!("PX4 SITL tree {}: {e}; {HOW_TO_POINT}", dir.display()))?;
        let tree = Px4Tree { root };
        for need in [tree.binary(), tree.etc().join("init.d-posix/rcS")] {
            if !need.is_file() {
                return Err(format!(
                    "{} is not a PX4 SITL tree: {} is missing; {HOW_TO_POINT}",
                    dir.display(),
                    need.display()
                ));
            }
        }
        Ok(tree)
    }

    /// The tree named by `cli`, else `rig`'s, else the environment's; `Ok(None)` when none is
    /// given. `rig_dir` relative paths are relative to `campaign_dir`.
    pub fn lookup(
        cli: Option<&Path>,
        rig_dir: Option<&Path>,
        campaign_dir: &Path,
    ) -> Result<Option<Px4Tree>, String> {
        // A tree that does not open is named with where it came from.
        let from = |source: &str, d: &Path| {
            Px4Tree::open(d)
                .map(Some)
                .map_err(|e| format!("{source}: {e}"))
        };
        if let Some(d) = cli {
            return from("--px4", d);
        }
        if let Some(d) = rig_dir {
            let d = if d.is_relative() {
                campaign_dir.join(d)
            } else {
                d.to_path_buf()
            };
            return from("the rig's px4_dir", &d);
        }
        match std::env::var_os(PX4_ENV) {
            Some(d) if !d.is_empty() => from(PX4_ENV, Path::new(&d)),
            _ => Ok(None),
        }
    }

    pub fn binary(&self) -> PathBuf {
        self.root.join("bin/px4")
    }

    pub fn etc(&self) -> PathBuf {
        self.root.join("etc")
    }

    /// `workdir/bin/`: `px4` linked to the tree's binary and every `px4-MODULE` linked to
    /// it. PX4's start-up script runs modules as `px4-MODULE` found next to the binary it
    /// was started as; a tree copied without its symbolic links (module files holding the
    /// text `px4`) runs this way too. Returns the path to start PX4 as.
    fn link_binaries(&self, workdir: &Path) -> Result<PathBuf, String> {
        let ctx = |e: io::Error| format!("link PX4's binaries into {}: {e}", workdir.display());
        let bin = workdir.join("bin");
        std::fs::create_dir_all(&bin).map_err(ctx)?;
        let px4 = bin.join("px4");
        std::os::unix::fs::symlink(self.binary(), &px4).map_err(ctx)?;
        let entries = std::fs::read_dir(self.root.join("bin")).map_err(ctx)?;
        for e in entries.flatten() {
            let name = e.file_name();
            let n = name.to_string_lossy();
            if !n.starts_with("px4-") {
                continue;
            }
            let target = if n.ends_with(".sh") {
                e.path()
            } else {
                PathBuf::from("px4")
            };
            std::os::unix::fs::symlink(target, bin.join(&name)).map_err(ctx)?;
        }
        Ok(px4)
    }

    /// Start PX4 as SITL instance `instance` in the (fresh) working directory `workdir`,
    /// its console (stdout and stderr) going to `workdir/px4-console.txt`.
    pub fn start(&self, workdir: &Path, instance: u16) -> Result<Px4Process, String> {
        // Absolute: PX4 runs inside it, so a relative path would no longer name it.
        let workdir = &std::path::absolute(workdir)
            .map_err(|e| format!("PX4's working directory {}: {e}", workdir.display()))?;
        std::fs::create_dir_all(workdir)
            .map_err(|e| format!("create PX4's working directory {}: {e}", workdir.display()))?;
        let bin = self.link_binaries(workdir)?;
        let rc = workdir.join("rc");
        std::fs::create_dir_all(&rc)
            .and_then(|()| std::fs::write(rc.join("px4-rc.mavlink"), MAVLINK_LINKS))
            .map_err(|e| format!("write PX4's link script into {}: {e}", rc.display()))?;
        let mut path = std::ffi::OsString::from(&rc);
        if let Some(p) = std::env::var_os("PATH") {
            path.push(":");
            path.push(p);
        }
        let console_path = workdir.join("px4-console.txt");
        let console = File::create(&console_path)
            .map_err(|e| format!("create {}: {e}", console_path.display()))?;
        let err = console
            .try_clone()
            .map_err(|e| format!("PX4 console: {e}"))?;
        let mut cmd = Command::new(&bin);
        cmd.arg("-d")
            .arg("-i")
            .arg(instance.to_string())
            .arg("-w")
            .arg(workdir)
            .arg(self.etc())
            .current_dir(workdir)
            .env("PX4_SYS_AUTOSTART", PX4_AIRFRAME)
            .env("PX4_SIM_MODEL", "none_iris")
            .env("PX4_SIM_HOST_ADDR", "127.0.0.1")
            .env("PATH", path)
            .stdin(Stdio::null())
            .stdout(Stdio::from(console))
            .stderr(Stdio::from(err))
            // Its own process group: PX4's start-up script and module clients are stopped
            // with it.
            .process_group(0);
        // PX4 must not outlive rflysat, however rflysat ends (Ctrl-C's immediate exit, SIGTERM,
        // SIGKILL, a crash): the kernel kills it when the thread that started it is gone. That
        // thread is the attempt's, which stops PX4 itself at the attempt's end.
        let parent = std::process::id() as libc::pid_t;
        // SAFETY: prctl(2), getppid(2) and _exit(2) are async-signal-safe and touch no memory
        // of the parent; nothing is allocated between fork and exec.
        unsafe {
            cmd.pre_exec(move || {
                if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL as libc::c_ulong) != 0 {
                    return Err(io::Error::last_os_error());
                }
                // rflysat died between fork and prctl: the death signal would never come.
                if libc::getppid() != parent {
                    libc::_exit(1);
                }
                Ok(())
            });
        }
        let child = cmd
            .spawn()
            .map_err(|e| format!("start {}: {e}", self.binary().display()))?;
        let mut p = Px4Process {
            child: Some(child),
            guard: None,
            workdir: workdir.to_path_buf(),
            console: console_path,
            started: Instant::now(),
            exit: None,
        };
        // The death signal ends PX4 itself; its start-up script and the module clients it runs
        // are ended by the guard (stopped with PX4 if it cannot start).
        let pgid = p.pid().unwrap_or(0);
        p.guard = Some(
            spawn_guard(pgid, workdir).map_err(|e| format!("start PX4's guard (/bin/sh): {e}"))?,
        );
        Ok(p)
    }
}

/// A watcher of one PX4 that kills PX4's whole process group (PX4, its start-up script, the
/// module clients the script runs) once rflysat is gone. It blocks reading a pipe only rflysat
/// holds open (close-on-exec: no other child inherits it), so it wakes however rflysat ends —
/// the kernel closes the pipe — and then kills the group. Its own process group keeps a
/// terminal's Ctrl-C from ending it first. rflysat stops it before stopping PX4 itself, so it
/// never signals a group after PX4 is reaped. Its command line names PX4's working directory.
fn spawn_guard(pgid: u32, workdir: &Path) -> io::Result<Child> {
    if pgid == 0 {
        return Err(io::Error::other("PX4 has no process id"));
    }
    Command::new("/bin/sh")
        .arg("-c")
        .arg("read _; kill -9 -\"$1\"")
        .arg("rflysat-px4-guard")
        .arg(pgid.to_string())
        .arg(workdir)
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .process_group(0)
        .spawn()
}

/// A running PX4; stopped and reaped when dropped.
#[derive(Debug)]
pub struct Px4Process {
    child: Option<Child>,
    /// [`spawn_guard`]'s watcher; its stdin is the pipe it waits on.
    guard: Option<Child>,
    workdir: PathBuf,
    console: PathBuf,
    pub started: Instant,
    exit: Option<ExitStatus>,
}

/// CPU time a process and its reaped children used, s (from /proc, Linux).
fn cpu_seconds(pid: u32) -> Option<f64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // Fields after the command name (which may contain spaces) start after the last ')'.
    let rest = stat.rsplit_once(')')?.1;
    let f: Vec<&str> = rest.split_whitespace().collect();
    // utime, stime, cutime, cstime are fields 14–17 (1-based), i.e. 11–14 after the name.
    let ticks: f64 = f
        .get(11..15)?
        .iter()
        .filter_map(|x| x.parse::<f64>().ok())
        .sum();
    Some(ticks / CLOCK_TICKS_PER_S)
}

/// USER_HZ on Linux (sysconf(_SC_CLK_TCK) is 100 on every mainstream architecture).
const CLOCK_TICKS_PER_S: f64 = 100.0;

impl Px4Process {
    pub fn pid(&self) -> Option<u32> {
        self.child.as_ref().map(Child::id)
    }

    pub fn workdir(&self) -> &Path {
        &self.workdir
    }

    pub fn console_path(&self) -> &Path {
        &self.console
    }

    /// CPU seconds PX4 has used so far (user + system), if readable.
    pub fn cpu_s(&self) -> Option<f64> {
        self.pid().and_then(cpu_seconds)
    }

    /// `Some(status)` once PX4 has exited (crashed or stopped).
    pub fn exited(&mut self) -> Option<ExitStatus> {
        if self.exit.is_none()
            && let Some(c) = self.child.as_mut()
            && let Ok(Some(st)) = c.try_wait()
        {
            self.exit = Some(st);
        }
        self.exit
    }

    /// The last `max_bytes` of PX4's console (for error messages).
    pub fn console_tail(&self, max_bytes: u64) -> String {
        let Ok(mut f) = File::open(&self.console) else {
            return String::new();
        };
        let len = f.metadata().map(|m| m.len()).unwrap_or(0);
        let _ = f.seek(SeekFrom::Start(len.saturating_sub(max_bytes)));
        let mut s = String::new();
        let _ = f.read_to_string(&mut s);
        s
    }

    /// Lines of PX4's console that mention `word` (e.g. a parameter name), trimmed, at
    /// most a few.
    pub fn console_lines_about(&self, word: &str) -> Vec<String> {
        let text = std::fs::read(&self.console).unwrap_or_default();
        String::from_utf8_lossy(&text)
            .lines()
            .filter(|l| l.contains(word))
            .map(|l| l.trim().to_string())
            .take(4)
            .collect()
    }

    /// Stop PX4: SIGTERM to its process group, SIGKILL after a grace period, reap. Returns
    /// PX4's CPU time (s) measured just before the stop, if readable.
    pub fn stop(&mut self) -> Option<f64> {
        if let Some(mut g) = self.guard.take() {
            let _ = g.kill();
            let _ = g.wait();
        }
        let cpu = self.cpu_s();
        let Some(mut child) = self.child.take() else {
            return cpu;
        };
        let pgid = child.id() as i32;
        if self.exit.is_none() {
            signal_group(pgid, libc::SIGTERM);
            let deadline = Instant::now() + STOP_GRACE;
            loop {
                match child.try_wait() {
                    Ok(Some(st)) => {
                        self.exit = Some(st);
                        break;
                    }
                    Ok(None) if Instant::now() < deadline => {
                        std::thread::sleep(Duration::from_millis(10));
                    }
                    _ => break,
                }
            }
        }
        // Whatever is left of the group (module clients, a PX4 that ignored SIGTERM).
        signal_group(pgid, libc::SIGKILL);
        if let Ok(st) = child.wait() {
            self.exit.get_or_insert(st);
        }
        cpu
    }

    /// PX4's ULog files in its working directory (`log/**/*.ulg`), oldest first.
    pub fn ulogs(&self) -> Vec<PathBuf> {
        let mut out = Vec::new();
        collect_ulogs(&self.workdir.join("log"), &mut out);
        out.sort();
        out
    }
}

fn collect_ulogs(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return;
    };
    for e in rd.flatten() {
        let p = e.path();
        if p.is_dir() {
            collect_ulogs(&p, out);
        } else if p.extension().is_some_and(|x| x == "ulg") {
            out.push(p);
        }
    }
}

fn signal_group(pgid: i32, sig: i32) {
    if pgid > 0 {
        // SAFETY: kill(2) with a negative pid signals a process group; no memory involved.
        unsafe {
            libc::kill(-pgid, sig);
        }
    }
}

impl Drop for Px4Process {
    fn drop(&mut self) {
        self.stop();
    }
}

/// Move `from` to `to` (rename, or copy and delete across file systems).
pub fn move_file(from: &Path, to: &Path) -> io::Result<()> {
    if std::fs::rename(from, to).is_ok() {
        return Ok(());
    }
    std::fs::copy(from, to)?;
    std::fs::remove_file(from)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_directory_without_bin_px4_is_refused_with_directions() {
        let d = tempfile::tempdir().unwrap();
        let e = Px4Tree::open(d.path()).unwrap_err();
        assert!(e.contains("bin/px4"), "{e}");
        assert!(e.contains("--px4"), "{e}");
        assert!(e.contains("RFLYSAT_PX4"), "{e}");
    }

    #[test]
    fn the_command_line_wins_over_the_rig() {
        let d = tempfile::tempdir().unwrap();
        let bad = d.path().join("nope");
        // The rig's (bad) directory is never looked at when --px4 is given; --px4 is.
        let e = Px4Tree::lookup(Some(&bad), Some(Path::new("/")), d.path()).unwrap_err();
        assert!(e.contains("nope"), "{e}");
        let e = Px4Tree::lookup(None, Some(Path::new("rel")), d.path()).unwrap_err();
        assert!(
            e.contains(&d.path().join("rel").display().to_string()),
            "{e}"
        );
    }

    #[test]
    fn cpu_time_of_this_process_is_readable() {
        let t = cpu_seconds(std::process::id()).expect("/proc/self/stat");
        assert!(t >= 0.0);
    }
}
