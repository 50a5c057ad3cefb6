//! The shell inside the scale-out recipes, run for real: the Kubernetes pod commands, the
//! GitHub workflow and composite-action steps, the Slurm scripts. `rflysat run` is played by a
//! test double that logs its arguments and exits with scripted codes (the recipes' job is to pass
//! the right shard and map exit codes); `rflysat merge` is the real binary.

use rflysat::results::Verdict;
use rflysat::results::{CampaignMeta, CaseResult, RESULTS_FORMAT, Results};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_rflysat");

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn yaml(rel: &str) -> Value {
    let text = std::fs::read_to_string(repo().join(rel)).unwrap();
    serde_saphyr::from_str(&text).unwrap()
}

/// The `run` text of the step whose `run` contains `needle`.
fn step_run(steps: &Value, needle: &str) -> String {
    steps
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|s| s["run"].as_str())
        .find(|r| r.contains(needle))
        .unwrap_or_else(|| panic!("no step running `{needle}`"))
        .to_string()
}

/// A scratch directory with a test double `fake/rflysat` and a wrapper `real/rflysat` (the
/// real binary; `report` doubled while this build has no report command).
struct Sandbox {
    dir: tempfile::TempDir,
}

const FAKE: &str = r#"#!/bin/bash
# Test double of rflysat: logs its arguments, copies $FAKE_RESULTS into the --out directory,
# and exits with the n-th code of $FAKE_CODES on its n-th call (the last one after that).
printf '%s\n' "$*" >> "$FAKE_LOG"
out=""
prev=""
for a in "$@"; do
    if [ "$prev" = "--out" ]; then out="$a"; fi
    prev="$a"
done
if [ -n "${FAKE_RESULTS:-}" ] && [ -n "$out" ]; then
    mkdir -p "$out" && cp "$FAKE_RESULTS" "$out/results.json"
fi
read -r -a codes <<< "${FAKE_CODES:-0}"
i=$(( $(wc -l < "$FAKE_LOG") - 1 ))
if [ "$i" -ge "${#codes[@]}" ]; then i=$(( ${#codes[@]} - 1 )); fi
exit "${codes[$i]}"
"#;

const REAL: &str = r#"#!/bin/bash
# The real rflysat; `report` is doubled when this build has none (it writes empty reports).
if [ "$1" = report ] && [ -z "${REAL_REPORT:-}" ]; then
    printf 'report %s\n' "$2" >> "$FAKE_LOG"
    d=$(dirname "$2")
    : > "$d/junit.xml"
    : > "$d/report.html"
    exit 0
fi
exec "$REAL_RFLYSAT" "$@"
"#;

impl Sandbox {
    fn new() -> Sandbox {
        let s = Sandbox {
            dir: tempfile::tempdir().unwrap(),
        };
        for (sub, text) in [("fake", FAKE), ("real", REAL)] {
            let d = s.path().join(sub);
            std::fs::create_dir_all(&d).unwrap();
            std::fs::write(d.join("rflysat"), text).unwrap();
            chmod_x(&d.join("rflysat"));
        }
        s
    }

    fn path(&self) -> &Path {
        self.dir.path()
    }

    fn log(&self) -> PathBuf {
        self.path().join("calls.log")
    }

    fn calls(&self) -> Vec<String> {
        std::fs::read_to_string(self.log())
            .unwrap_or_default()
            .lines()
            .map(str::to_string)
            .collect()
    }

    /// `interpreter -c script` in the sandbox, with `bin` ("fake" or "real") first on PATH.
    fn sh(&self, interpreter: &str, script: &str, bin: &str, env: &[(&str, &str)]) -> Output {
        let path = format!(
            "{}:{}",
            self.path().join(bin).display(),
            std::env::var("PATH").unwrap_or_default()
        );
        let mut c = Command::new(interpreter);
        c.arg("-c")
            .arg(script)
            .current_dir(self.path())
            .env("PATH", path)
            .env("FAKE_LOG", self.log())
            .env("REAL_RFLYSAT", BIN);
        if has_report_command() {
            c.env("REAL_REPORT", "1");
        }
        for (k, v) in env {
            c.env(k, v);
        }
        c.output().unwrap()
    }
}

fn chmod_x(p: &Path) {
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(p, std::fs::Permissions::from_mode(0o755)).unwrap();
}

fn has_report_command() -> bool {
    Command::new(BIN)
        .args(["report", "--help"])
        .output()
        .is_ok_and(|o| o.status.success())
}

fn code(o: &Output) -> Option<i32> {
    o.status.code()
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn meta(cases: usize, selected: usize, shard: Option<String>) -> CampaignMeta {
    CampaignMeta {
        results_format: RESULTS_FORMAT,
        id: "demo".into(),
        name: "demo".into(),
        description: String::new(),
        source: "campaign.yaml".into(),
        source_sha256: "5ca1ab1e".into(),
        rflysat_version: env!("CARGO_PKG_VERSION").into(),
        catalog: "rflysim-default".into(),
        requirements: vec![],
        hazards: vec![],
        densities: vec![],
        mitigations: vec![],
        elos: Default::default(),
        assessment: Default::default(),
        gates: Default::default(),
        filter: None,
        shard,
        cases_in_campaign: cases,
        cases_selected: selected,
        reproduce: "rflysat run campaign.yaml".into(),
    }
}

fn case(index: usize, verdict: Verdict) -> CaseResult {
    CaseResult {
        index,
        id: format!("D{index}"),
        hash: format!(
            "{:016x}",
            0x9e37_79b9_7f4a_7c15u64.wrapping_mul(index as u64 + 1)
        ),
        seed: 1,
        mode: Default::default(),
        frame: "rflysim-quadx-default".into(),
        traces: vec![],
        faults: vec![],
        legacy_sequence: None,
        verdict,
        gate_failures: vec![],
        error: (verdict == Verdict::RigError).then(|| "rig link lost".to_string()),
        rig: None,
        attempts: vec![],
        flaky: false,
        rig_run: None,
        assessment: None,
    }
}

/// Shard `k` of `n` of a run with these verdicts (case i in shard i mod n + 1).
fn shard_results(verdicts: &[Verdict], k: usize, n: usize) -> Results {
    let cases: Vec<CaseResult> = verdicts
        .iter()
        .enumerate()
        .filter(|(i, _)| i % n + 1 == k)
        .map(|(i, v)| case(i, *v))
        .collect();
    Results {
        campaign: meta(verdicts.len(), cases.len(), Some(format!("{k}/{n}"))),
        cases,
        searches: vec![],
        monte_carlo: vec![],
        twin: None,
    }
}

fn write_results(dir: &Path, r: &Results) {
    std::fs::create_dir_all(dir).unwrap();
    r.write_to_dir(dir).unwrap();
}

const ONE_FAIL: [Verdict; 6] = [
    Verdict::Pass,
    Verdict::Pass,
    Verdict::Fail,
    Verdict::Pass,
    Verdict::Pass,
    Verdict::Pass,
];

// ---- Kubernetes ----------------------------------------------------------------------------

fn pod_script(file: &str) -> String {
    yaml(file)
        .pointer("/spec/template/spec/containers/0/args/0")
        .and_then(Value::as_str)
        .unwrap()
        .to_string()
}

#[test]
fn a_shard_pod_flies_shard_index_plus_one_and_exits_with_rflysats_code() {
    let sb = Sandbox::new();
    let script = pod_script("deploy/kubernetes/shards-job.yaml");
    let o = sb.sh(
        "sh",
        &script,
        "fake",
        &[
            ("JOB_COMPLETION_INDEX", "2"),
            ("SHARDS", "4"),
            ("FAKE_CODES", "1"),
        ],
    );
    assert_eq!(code(&o), Some(1), "{}", text(&o));
    assert_eq!(
        sb.calls(),
        ["run /campaign/campaign.yaml --shard 3/4 --out /results/shard-2 --jobs 2 --quiet"]
    );
}

#[test]
fn the_merge_pod_treats_a_missing_shard_as_infrastructure_and_otherwise_exits_with_the_gate() {
    let sb = Sandbox::new();
    let results = sb.path().join("results");
    let script = pod_script("deploy/kubernetes/merge-job.yaml")
        .replace("/results/", &format!("{}/", results.display()));
    for k in 1..=3 {
        write_results(
            &results.join(format!("shard-{}", k - 1)),
            &shard_results(&ONE_FAIL, k, 4),
        );
    }
    let o = sb.sh("sh", &script, "real", &[("SHARDS", "4")]);
    assert_eq!(code(&o), Some(3), "{}", text(&o));
    assert!(
        text(&o).contains("shard-3/results.json is missing"),
        "{}",
        text(&o)
    );
    assert!(!results.join("merged").exists());

    write_results(&results.join("shard-3"), &shard_results(&ONE_FAIL, 4, 4));
    // A stale directory of an earlier run with more shards is not merged in.
    write_results(
        &results.join("shard-4"),
        &shard_results(&[Verdict::Fail; 9], 5, 5),
    );
    let o = sb.sh("sh", &script, "real", &[("SHARDS", "4")]);
    assert_eq!(code(&o), Some(1), "{}", text(&o));
    assert!(text(&o).contains("gate FAILED (exit 1)"));
    let merged: Results =
        serde_json::from_slice(&std::fs::read(results.join("merged/results.json")).unwrap())
            .unwrap();
    assert_eq!(merged.cases.len(), ONE_FAIL.len());
    assert!(
        results.join("merged/junit.xml").exists(),
        "reports written despite the failed gate"
    );
}

// ---- GitHub workflow and action --------------------------------------------------------------

/// GitHub's expression substitution, for the one expression the shard step uses.
fn with_matrix_shard(script: &str, k: &str) -> String {
    script.replace("${{ matrix.shard }}", k)
}

#[test]
fn the_workflow_shard_step_defers_a_failed_gate_and_fails_on_infrastructure() {
    let w = yaml(".github/workflows/campaign-example.yml");
    let script = with_matrix_shard(&step_run(&w["jobs"]["shard"]["steps"], "rflysat run"), "2");
    let env = [("CAMPAIGN", "campaigns/paper-rt.yaml"), ("SHARDS", "3")];

    let sb = Sandbox::new();
    let o = sb.sh(
        "bash",
        &format!("set -e\n{script}"),
        "fake",
        &[env[0], env[1], ("FAKE_CODES", "1")],
    );
    assert_eq!(
        code(&o),
        Some(0),
        "a gate failure is the merge job's to apply: {}",
        text(&o)
    );
    assert!(text(&o).contains("gate failed (exit 1)"));
    assert_eq!(
        sb.calls(),
        ["run campaigns/paper-rt.yaml --shard 2/3 --out shard-2"]
    );
    assert_eq!(
        std::fs::read_to_string(sb.path().join("shard-2/exit-code")).unwrap(),
        "1\n"
    );

    let sb = Sandbox::new();
    let o = sb.sh(
        "bash",
        &format!("set -e\n{script}"),
        "fake",
        &[env[0], env[1], ("FAKE_CODES", "3")],
    );
    assert_eq!(code(&o), Some(3));
    assert!(text(&o).contains("infrastructure error (exit 3)"));
    assert_eq!(
        std::fs::read_to_string(sb.path().join("shard-2/exit-code")).unwrap(),
        "3\n"
    );
}

/// Run the example's merge step then its gate step; returns (merge output `code`, gate output).
fn merge_then_gate(sb: &Sandbox) -> (String, Output) {
    let w = yaml(".github/workflows/campaign-example.yml");
    let steps = &w["jobs"]["merge"]["steps"];
    let gh_out = sb.path().join("github-output");
    let _ = std::fs::remove_file(&gh_out);
    let gh = gh_out.display().to_string();
    let o = sb.sh(
        "bash",
        &format!("set -e\n{}", step_run(steps, "rflysat merge")),
        "real",
        &[("SHARDS", "3"), ("GITHUB_OUTPUT", &gh)],
    );
    assert_eq!(
        code(&o),
        Some(0),
        "the merge step records the code, the gate step applies it"
    );
    let out = std::fs::read_to_string(&gh_out).unwrap();
    let merge_code = out
        .lines()
        .find_map(|l| l.strip_prefix("code="))
        .unwrap()
        .to_string();
    let gate = step_run(steps, "exit \"$CODE\"");
    let g = sb.sh(
        "bash",
        &format!("set -e\n{gate}"),
        "real",
        &[("CODE", &merge_code)],
    );
    (merge_code, g)
}

#[test]
fn the_workflow_merge_job_gates_on_the_merged_results() {
    let sb = Sandbox::new();
    for k in 1..=3 {
        write_results(
            &sb.path().join(format!("shards/shard-{k}")),
            &shard_results(&ONE_FAIL, k, 3),
        );
    }
    let (c, gate) = merge_then_gate(&sb);
    assert_eq!(c, "1");
    assert_eq!(code(&gate), Some(1));
    assert!(text(&gate).contains("::error title=rflysat gate failed (exit 1)::"));
    assert!(sb.path().join("merged/results.json").exists());

    let sb = Sandbox::new();
    for k in 1..=3 {
        write_results(
            &sb.path().join(format!("shards/shard-{k}")),
            &shard_results(&[Verdict::Pass; 4], k, 3),
        );
    }
    let (c, gate) = merge_then_gate(&sb);
    assert_eq!((c.as_str(), code(&gate)), ("0", Some(0)));
}

#[test]
fn the_workflow_merge_job_reports_a_missing_shard_as_its_exit_code_or_infrastructure() {
    for (shard_exit, expected) in [(None, "3"), (Some("3"), "3"), (Some("2"), "2")] {
        let sb = Sandbox::new();
        for k in 1..=2 {
            write_results(
                &sb.path().join(format!("shards/shard-{k}")),
                &shard_results(&ONE_FAIL, k, 3),
            );
        }
        if let Some(e) = shard_exit {
            let d = sb.path().join("shards/shard-3");
            std::fs::create_dir_all(&d).unwrap();
            std::fs::write(d.join("exit-code"), format!("{e}\n")).unwrap();
        }
        let (c, gate) = merge_then_gate(&sb);
        assert_eq!(c, expected, "shard 3 exit {shard_exit:?}");
        assert_eq!(code(&gate), Some(expected.parse().unwrap()));
        if expected == "3" {
            assert!(text(&gate).contains("infrastructure error (exit 3)"));
        }
        assert!(
            !sb.path().join("merged").exists(),
            "no merge of an incomplete run"
        );
    }
}

fn jq_available() -> bool {
    Command::new("jq")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success())
}

#[test]
fn the_action_passes_its_inputs_sets_verdict_counts_and_fails_with_the_exit_code() {
    if !jq_available() {
        println!("skipping: jq is not installed (GitHub's runners have it)");
        return;
    }
    let a = yaml("action.yml");
    let script = step_run(&a["runs"]["steps"], "rflysat run");
    let sb = Sandbox::new();
    let results = sb.path().join("prepared.json");
    let r = Results {
        campaign: meta(4, 4, Some("2/4".into())),
        cases: vec![
            case(0, Verdict::Pass),
            case(1, Verdict::Fail),
            case(2, Verdict::RigError),
            case(3, Verdict::Pass),
        ],
        searches: vec![],
        monte_carlo: vec![],
        twin: None,
    };
    std::fs::write(&results, serde_json::to_string_pretty(&r).unwrap()).unwrap();
    let gh_out = sb.path().join("github-output");
    let summary = sb.path().join("summary.md");
    let env = [
        ("RFLYSAT_CAMPAIGN", "campaigns/paper-rt.yaml"),
        ("RFLYSAT_SHARD", "2/4"),
        ("RFLYSAT_OUT", "shard-2"),
        ("RFLYSAT_FILTER", "kind(motor_*) & !frame(*x450*)"),
        ("RFLYSAT_JOBS", "2"),
        ("RFLYSAT_ARGS", "--plots none  --fail-fast"),
        ("FAKE_CODES", "3"),
        ("FAKE_RESULTS", results.to_str().unwrap()),
        ("GITHUB_OUTPUT", gh_out.to_str().unwrap()),
        ("GITHUB_STEP_SUMMARY", summary.to_str().unwrap()),
    ];
    // GitHub runs composite `shell: bash` steps as `bash -e`.
    let o = sb.sh("bash", &format!("set -e\n{script}"), "fake", &env);
    assert_eq!(code(&o), Some(3), "{}", text(&o));
    assert!(text(&o).contains("::error title=rflysat infrastructure error (exit 3)::"));
    assert_eq!(
        sb.calls(),
        [
            "run campaigns/paper-rt.yaml --out shard-2 --shard 2/4 --filter kind(motor_*) & !frame(*x450*) --jobs 2 --plots none --fail-fast"
        ]
    );
    let outputs = std::fs::read_to_string(&gh_out).unwrap();
    for line in [
        "exit-code=3",
        "results=shard-2/results.json",
        "total=4",
        "passed=2",
        "failed=1",
        "errors=0",
        "rig-errors=1",
    ] {
        assert!(
            outputs.lines().any(|l| l == line),
            "{line} not in\n{outputs}"
        );
    }
    let table = std::fs::read_to_string(&summary).unwrap();
    assert!(table.contains("### rflysat demo shard 2/4"), "{table}");
    assert!(table.contains("| 4 | 2 | 1 | 0 | 1 | 3 |"), "{table}");
}

#[test]
fn the_action_without_results_sets_an_empty_results_output() {
    let a = yaml("action.yml");
    let script = step_run(&a["runs"]["steps"], "rflysat run");
    let sb = Sandbox::new();
    let gh_out = sb.path().join("github-output");
    let env = [
        ("RFLYSAT_CAMPAIGN", "missing.yaml"),
        ("RFLYSAT_SHARD", ""),
        ("RFLYSAT_OUT", "out"),
        ("RFLYSAT_FILTER", ""),
        ("RFLYSAT_JOBS", ""),
        ("RFLYSAT_ARGS", ""),
        ("FAKE_CODES", "2"),
        ("GITHUB_OUTPUT", gh_out.to_str().unwrap()),
    ];
    let o = sb.sh("bash", &format!("set -e\n{script}"), "fake", &env);
    assert_eq!(code(&o), Some(2));
    assert!(text(&o).contains("invalid input (exit 2)"));
    assert_eq!(sb.calls(), ["run missing.yaml --out out"]);
    let outputs = std::fs::read_to_string(&gh_out).unwrap();
    assert!(outputs.lines().any(|l| l == "results="), "{outputs}");
    assert!(outputs.lines().any(|l| l == "exit-code=2"), "{outputs}");
}

// ---- Slurm -----------------------------------------------------------------------------------

fn sbatch_script(name: &str) -> PathBuf {
    repo().join("deploy/slurm").join(name)
}

fn slurm_shard(sb: &Sandbox, task: &str, codes: &str) -> Output {
    let fake = sb.path().join("fake/rflysat");
    Command::new("bash")
        .arg(sbatch_script("campaign.sbatch"))
        .args(["campaign.yaml", "res"])
        .current_dir(sb.path())
        .env("SLURM_ARRAY_TASK_ID", task)
        .env("SHARDS", "5")
        .env("RFLYSAT", fake)
        .env("RFLYSAT_RETRIES", "2")
        .env("FAKE_LOG", sb.log())
        .env("FAKE_CODES", codes)
        .env_remove("SLURM_CPUS_PER_TASK")
        .output()
        .unwrap()
}

#[test]
fn a_slurm_array_task_flies_its_shard_and_retries_only_infrastructure_errors() {
    let call = "run campaign.yaml --shard 3/5 --out res/shard-3 --jobs 1 --quiet";
    let sb = Sandbox::new();
    let o = slurm_shard(&sb, "3", "3 3 0");
    assert_eq!(code(&o), Some(0), "{}", text(&o));
    assert_eq!(sb.calls(), [call, call, call], "two retries after exit 3");

    let sb = Sandbox::new();
    let o = slurm_shard(&sb, "3", "3");
    assert_eq!(code(&o), Some(3));
    assert_eq!(
        sb.calls().len(),
        3,
        "gives up after RFLYSAT_RETRIES retries"
    );

    let sb = Sandbox::new();
    let o = slurm_shard(&sb, "3", "1");
    assert_eq!(code(&o), Some(1));
    assert_eq!(sb.calls(), [call], "a failed gate is not retried");
    assert!(text(&o).contains("a gate failed (exit 1)"));

    let sb = Sandbox::new();
    let o = slurm_shard(&sb, "6", "0");
    assert_eq!(code(&o), Some(2), "task 6 of SHARDS=5");
    assert!(sb.calls().is_empty());
}

#[test]
fn the_slurm_merge_checks_every_shard_then_merges_reports_and_gates() {
    let sb = Sandbox::new();
    let res = sb.path().join("res");
    for k in 1..=2 {
        write_results(
            &res.join(format!("shard-{k}")),
            &shard_results(&ONE_FAIL, k, 3),
        );
    }
    let merge = |sb: &Sandbox| {
        Command::new("bash")
            .arg(sbatch_script("merge.sbatch"))
            .arg("res")
            .current_dir(sb.path())
            .env("SHARDS", "3")
            .env("RFLYSAT", sb.path().join("real/rflysat"))
            .env("REAL_RFLYSAT", BIN)
            .env("FAKE_LOG", sb.log())
            .envs(has_report_command().then_some(("REAL_REPORT", "1")))
            .output()
            .unwrap()
    };
    let o = merge(&sb);
    assert_eq!(code(&o), Some(3), "{}", text(&o));
    assert!(text(&o).contains("shard-3/results.json is missing"));
    write_results(&res.join("shard-3"), &shard_results(&ONE_FAIL, 3, 3));
    let o = merge(&sb);
    assert_eq!(code(&o), Some(1), "{}", text(&o));
    assert!(res.join("merged/results.json").exists() && res.join("merged/junit.xml").exists());
}

#[test]
fn slurm_submit_queues_the_merge_after_any_end_of_the_array() {
    let sb = Sandbox::new();
    let bin = sb.path().join("sbatch-bin");
    std::fs::create_dir_all(&bin).unwrap();
    // sbatch double: logs its arguments, answers job ids 100, 101, ... (`--parsable` form).
    std::fs::write(
        bin.join("sbatch"),
        "#!/bin/bash\nprintf '%s\\n' \"$*\" >> \"$FAKE_LOG\"\necho \"$((99 + $(wc -l < \"$FAKE_LOG\")));cluster\"\n",
    )
    .unwrap();
    chmod_x(&bin.join("sbatch"));
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let submit = |n: &str| {
        Command::new("bash")
            .arg(sbatch_script("submit.sh"))
            .args(["c.yaml", "res", n, "--partition=sil"])
            .current_dir(sb.path())
            .env("PATH", &path)
            .env("FAKE_LOG", sb.log())
            .output()
            .unwrap()
    };
    let o = submit("4");
    assert_eq!(code(&o), Some(0), "{}", text(&o));
    let here = sbatch_script("");
    let calls = sb.calls();
    assert_eq!(
        calls,
        [
            format!(
                "--parsable --array=1-4 --export=ALL,SHARDS=4 --partition=sil {}campaign.sbatch c.yaml res",
                here.display()
            ),
            format!(
                "--parsable --dependency=afterany:100 --export=ALL,SHARDS=4 --partition=sil {}merge.sbatch res",
                here.display()
            ),
        ]
    );
    assert!(text(&o).contains("merge:  job 101"));
    let o = submit("0");
    assert_eq!(code(&o), Some(2));
}
