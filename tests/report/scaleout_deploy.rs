//! The scale-out recipes as files: every YAML parses, and the keys that make them work are
//! there — the Indexed Job shards by its completion index, the matrix and N agree, the merge
//! step merges and reports, exit codes map to retry / no retry. The shell inside them is run in
//! `scaleout_scripts.rs`.

use serde_json::Value;
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn read(rel: &str) -> String {
    let p = repo().join(rel);
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn yaml(rel: &str) -> Value {
    serde_saphyr::from_str::<Value>(&read(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

fn at<'a>(v: &'a Value, pointer: &str) -> &'a Value {
    v.pointer(pointer)
        .unwrap_or_else(|| panic!("missing {pointer} in {v:#}"))
}

fn str_at<'a>(v: &'a Value, pointer: &str) -> &'a str {
    at(v, pointer)
        .as_str()
        .unwrap_or_else(|| panic!("{pointer} is not a string"))
}

/// The step of a job whose `run` or `uses` contains `needle`.
fn step<'a>(job: &'a Value, needle: &str) -> &'a Value {
    at(job, "/steps")
        .as_array()
        .unwrap()
        .iter()
        .find(|s| {
            ["run", "uses"].iter().any(|k| {
                s.get(k)
                    .and_then(Value::as_str)
                    .is_some_and(|t| t.contains(needle))
            })
        })
        .unwrap_or_else(|| panic!("no step with `{needle}`"))
}

/// The rules of a podFailurePolicy, as (action, exit codes).
fn exit_code_rules(job: &Value) -> Vec<(String, Vec<i64>)> {
    at(job, "/spec/podFailurePolicy/rules")
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|r| {
            let codes = r.pointer("/onExitCodes/values")?.as_array()?;
            assert_eq!(r.pointer("/onExitCodes/operator"), Some(&Value::from("In")));
            Some((
                r["action"].as_str()?.to_string(),
                codes.iter().filter_map(Value::as_i64).collect(),
            ))
        })
        .collect()
}

fn action_for(rules: &[(String, Vec<i64>)], code: i64) -> &str {
    rules
        .iter()
        .find(|(_, codes)| codes.contains(&code))
        .map(|(a, _)| a.as_str())
        .unwrap_or_else(|| panic!("no rule for exit code {code}"))
}

fn env_value<'a>(container: &'a Value, name: &str) -> &'a str {
    at(container, "/env")
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["name"] == name)
        .and_then(|e| e["value"].as_str())
        .unwrap_or_else(|| panic!("no env {name}"))
}

fn yaml_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            yaml_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "yaml" || x == "yml") {
            out.push(p);
        }
    }
}

#[test]
fn every_scale_out_yaml_file_parses() {
    let mut files = vec![repo().join("action.yml")];
    yaml_files(&repo().join(".github/workflows"), &mut files);
    yaml_files(&repo().join("deploy"), &mut files);
    assert!(files.len() >= 7, "{files:?}");
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        let v: Value =
            serde_saphyr::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        assert!(v.is_object(), "{}: not a mapping", f.display());
    }
}

#[test]
fn the_shards_job_is_indexed_and_flies_shard_index_plus_one_of_completions() {
    let job = yaml("deploy/kubernetes/shards-job.yaml");
    assert_eq!(str_at(&job, "/kind"), "Job");
    assert_eq!(str_at(&job, "/spec/completionMode"), "Indexed");
    let n = at(&job, "/spec/completions").as_u64().unwrap();
    let parallelism = at(&job, "/spec/parallelism").as_u64().unwrap();
    assert!(n >= 2 && (1..=n).contains(&parallelism));
    assert_eq!(str_at(&job, "/spec/template/spec/restartPolicy"), "Never");
    let c = at(&job, "/spec/template/spec/containers/0");
    assert_eq!(
        env_value(c, "SHARDS"),
        n.to_string(),
        "SHARDS must equal completions"
    );
    let cmd = at(c, "/args/0").as_str().unwrap();
    assert!(cmd.contains("rflysat run /campaign/campaign.yaml"), "{cmd}");
    assert!(
        cmd.contains("--shard $((JOB_COMPLETION_INDEX+1))/$SHARDS"),
        "{cmd}"
    );
    assert!(
        cmd.contains("--out /results/shard-$JOB_COMPLETION_INDEX"),
        "{cmd}"
    );
    assert_eq!(at(c, "/command"), &serde_json::json!(["/bin/sh", "-c"]));
}

#[test]
fn a_failed_gate_is_not_retried_and_an_infrastructure_error_is() {
    let job = yaml("deploy/kubernetes/shards-job.yaml");
    let rules = exit_code_rules(&job);
    assert_eq!(
        action_for(&rules, 1),
        "FailIndex",
        "gate failed: no retry, others go on"
    );
    assert_eq!(action_for(&rules, 2), "FailJob", "invalid campaign");
    assert_eq!(action_for(&rules, 3), "Count", "infrastructure: retry");
    assert!(at(&job, "/spec/backoffLimitPerIndex").as_u64().unwrap() >= 1);
    for r in at(&job, "/spec/podFailurePolicy/rules").as_array().unwrap() {
        if let Some(name) = r.pointer("/onExitCodes/containerName") {
            assert_eq!(
                name,
                &at(&job, "/spec/template/spec/containers/0/name").clone()
            );
        }
    }
    let merge = yaml("deploy/kubernetes/merge-job.yaml");
    let rules = exit_code_rules(&merge);
    assert_eq!(action_for(&rules, 1), "FailJob");
    assert_eq!(action_for(&rules, 3), "Count");
    assert!(at(&merge, "/spec/backoffLimit").as_u64().unwrap() >= 1);
}

#[test]
fn the_merge_job_merges_every_shard_then_reports() {
    let shards = yaml("deploy/kubernetes/shards-job.yaml");
    let merge = yaml("deploy/kubernetes/merge-job.yaml");
    assert_eq!(str_at(&merge, "/kind"), "Job");
    let c = at(&merge, "/spec/template/spec/containers/0");
    assert_eq!(
        env_value(c, "SHARDS"),
        at(&shards, "/spec/completions").to_string(),
        "merge SHARDS must equal the shards Job's completions"
    );
    let script = at(c, "/args/0").as_str().unwrap();
    let merge_at = script.find("rflysat merge").expect("rflysat merge");
    let report_at = script
        .find("rflysat report /results/merged/results.json")
        .expect("rflysat report");
    assert!(merge_at < report_at);
    assert!(script.contains("--out /results/merged"));
    assert!(
        script.contains("/results/shard-$i"),
        "merges shard-0 .. shard-(SHARDS-1)"
    );
    assert!(
        script.contains("exit \"$code\""),
        "the pod exits with the merge's gate code"
    );
}

#[test]
fn the_jobs_share_one_read_write_many_volume_and_the_campaign_configmap() {
    let pvc = yaml("deploy/kubernetes/results-pvc.yaml");
    let cm = yaml("deploy/kubernetes/campaign-configmap.yaml");
    assert_eq!(str_at(&pvc, "/kind"), "PersistentVolumeClaim");
    assert!(
        at(&pvc, "/spec/accessModes")
            .as_array()
            .unwrap()
            .contains(&Value::from("ReadWriteMany"))
    );
    assert_eq!(str_at(&cm, "/kind"), "ConfigMap");
    assert!(at(&cm, "/data/campaign.yaml").is_string());
    let claim = str_at(&pvc, "/metadata/name");
    for file in [
        "deploy/kubernetes/shards-job.yaml",
        "deploy/kubernetes/merge-job.yaml",
    ] {
        let job = yaml(file);
        let volumes = at(&job, "/spec/template/spec/volumes").as_array().unwrap();
        let results = volumes
            .iter()
            .find(|v| v.pointer("/persistentVolumeClaim/claimName") == Some(&Value::from(claim)))
            .unwrap_or_else(|| panic!("{file}: no volume of claim {claim}"));
        let mounts = at(&job, "/spec/template/spec/containers/0/volumeMounts");
        let mounted_at = |vol: &Value| {
            mounts
                .as_array()
                .unwrap()
                .iter()
                .find(|m| m["name"] == vol["name"])
                .and_then(|m| m["mountPath"].as_str())
                .map(str::to_string)
        };
        assert_eq!(mounted_at(results).as_deref(), Some("/results"), "{file}");
        if file.contains("shards") {
            let campaign = volumes
                .iter()
                .find(|v| v.pointer("/configMap/name") == Some(at(&cm, "/metadata/name")))
                .expect("the campaign ConfigMap volume");
            assert_eq!(mounted_at(campaign).as_deref(), Some("/campaign"));
        }
    }
}

#[test]
fn the_image_is_built_in_rust_and_run_on_debian_slim() {
    let d = read("deploy/Dockerfile");
    let froms: Vec<&str> = d.lines().filter(|l| l.starts_with("FROM ")).collect();
    assert_eq!(froms.len(), 2, "multi-stage: {froms:?}");
    assert!(froms[0].starts_with("FROM rust:1.95") && froms[0].ends_with(" AS build"));
    assert!(froms[1].starts_with("FROM debian:") && froms[1].contains("-slim"));
    assert!(d.contains("cargo build --release --locked"));
    assert!(d.contains("ENTRYPOINT [\"rflysat\"]"));
    // The manifests run as the image's user, so the results volume is writable.
    let uid = "10001";
    assert!(d.contains(&format!("--uid {uid}")));
    let job = yaml("deploy/kubernetes/shards-job.yaml");
    assert_eq!(
        at(&job, "/spec/template/spec/securityContext/runAsUser").to_string(),
        uid
    );
}

#[test]
fn the_example_workflow_runs_a_matrix_of_shards_then_merges_reports_and_gates() {
    let w = yaml(".github/workflows/campaign-example.yml");
    // `on` must stay a key (YAML 1.1 parsers read it as true; GitHub reads it as a key).
    assert!(w.get("on").is_some(), "{w:#}");
    let n: u64 = at(&w, "/env/SHARDS").as_u64().expect("SHARDS is a number");
    assert!(n >= 2);
    let build = at(&w, "/jobs/build");
    let gen_matrix = str_at(step(build, "range(1;"), "/run");
    assert!(gen_matrix.contains("$SHARDS"), "{gen_matrix}");
    let shard = at(&w, "/jobs/shard");
    assert_eq!(
        str_at(shard, "/strategy/matrix/shard"),
        "${{ fromJSON(needs.build.outputs.shards) }}"
    );
    assert_eq!(at(shard, "/strategy/fail-fast"), &Value::Bool(false));
    let run = str_at(step(shard, "rflysat run"), "/run");
    assert!(
        run.contains(
            "rflysat run \"$CAMPAIGN\" --shard ${{ matrix.shard }}/$SHARDS --out shard-${{ matrix.shard }}"
        ),
        "{run}"
    );
    let upload = step(shard, "actions/upload-artifact@");
    assert_eq!(str_at(upload, "/if"), "always()");
    assert_eq!(str_at(upload, "/with/name"), "shard-${{ matrix.shard }}");

    let merge = at(&w, "/jobs/merge");
    assert!(
        at(merge, "/needs")
            .as_array()
            .unwrap()
            .contains(&Value::from("shard"))
    );
    assert!(str_at(merge, "/if").starts_with("always()"));
    let download = merge["steps"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s.pointer("/with/pattern").is_some())
        .expect("a download of every shard artifact");
    assert_eq!(str_at(download, "/with/pattern"), "shard-*");
    let m = str_at(step(merge, "rflysat merge"), "/run");
    assert!(
        m.contains("rflysat merge \"${inputs[@]}\" --out merged"),
        "{m}"
    );
    assert!(str_at(step(merge, "rflysat report"), "/run").contains("merged/results.json"));
    let junit = step(merge, "action-junit-report@");
    assert_eq!(str_at(junit, "/with/report_paths"), "merged/junit.xml");
    let html = merge["steps"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| {
            s["uses"]
                .as_str()
                .is_some_and(|u| u.starts_with("actions/upload-artifact@"))
                && s.pointer("/with/path") == Some(&Value::from("merged/"))
        })
        .expect("the report uploaded as an artifact");
    assert_eq!(str_at(html, "/if"), "always()");
    let steps = merge["steps"].as_array().unwrap();
    let gate = steps.last().unwrap();
    assert_eq!(str_at(gate, "/name"), "Gate");
    assert_eq!(str_at(gate, "/env/CODE"), "${{ steps.merge.outputs.code }}");
    assert!(str_at(gate, "/run").contains("exit \"$CODE\""));
    assert!(str_at(gate, "/run").contains("infrastructure error (exit 3)"));
}

#[test]
fn the_project_ci_still_runs_fmt_clippy_and_the_readme_test_command() {
    let ci = yaml(".github/workflows/ci.yml");
    let runs: Vec<&str> = at(&ci, "/jobs/test/steps")
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|s| s["run"].as_str())
        .collect();
    assert!(runs.contains(&"cargo fmt --check"));
    assert!(runs.contains(&"cargo clippy --all-targets -- -D warnings"));
    assert!(runs.contains(&"bash .ci/run"));
    assert!(read(".ci/run").contains("cargo test --release"));
    assert!(read("README.md").contains("cargo test --release"));
}

#[test]
fn the_composite_action_takes_the_documented_inputs_and_exposes_its_outputs() {
    let a = yaml("action.yml");
    assert_eq!(str_at(&a, "/runs/using"), "composite");
    assert_eq!(at(&a, "/inputs/campaign/required"), &Value::Bool(true));
    for input in ["shard", "out", "filter", "jobs", "args"] {
        assert_eq!(
            at(&a, &format!("/inputs/{input}/required")),
            &Value::Bool(false),
            "{input}"
        );
    }
    for output in [
        "results",
        "exit-code",
        "total",
        "passed",
        "failed",
        "errors",
        "rig-errors",
    ] {
        assert_eq!(
            str_at(&a, &format!("/outputs/{output}/value")),
            format!("${{{{ steps.run.outputs.{output} }}}}")
        );
    }
    let steps = at(&a, "/runs/steps").as_array().unwrap();
    for s in steps.iter().filter(|s| s.get("run").is_some()) {
        assert_eq!(
            s["shell"], "bash",
            "composite run steps need a shell: {s:#}"
        );
    }
    let build = step(at(&a, "/runs"), "cargo install");
    assert!(str_at(build, "/run").contains("--path \"$GITHUB_ACTION_PATH\""));
    assert_eq!(
        str_at(build, "/if"),
        "steps.cache.outputs.cache-hit != 'true'"
    );
    let cache = step(at(&a, "/runs"), "actions/cache@");
    assert_eq!(str_at(cache, "/id"), "cache");
    let run = step(at(&a, "/runs"), "rflysat run");
    assert_eq!(str_at(run, "/id"), "run");
    // Inputs reach the script through env (no expression spliced into the shell text).
    assert!(!str_at(run, "/run").contains("${{"));
    assert_eq!(str_at(run, "/env/RFLYSAT_SHARD"), "${{ inputs.shard }}");
}

#[test]
fn the_slurm_array_maps_the_task_id_to_the_shard_and_queues_the_merge_after_any_end() {
    let s = read("deploy/slurm/campaign.sbatch");
    assert!(s.starts_with("#!/bin/bash\n"));
    assert!(s.lines().any(|l| l.starts_with("#SBATCH --array=1-")));
    assert!(
        s.contains(
            "--shard \"$SLURM_ARRAY_TASK_ID/$shards\" --out \"$results/shard-$SLURM_ARRAY_TASK_ID\""
        ),
        "{s}"
    );
    let submit = read("deploy/slurm/submit.sh");
    assert!(submit.contains("--array=\"1-$n\""));
    assert!(submit.contains("--dependency=\"afterany:$array\""));
    let merge = read("deploy/slurm/merge.sbatch");
    assert!(merge.contains("\"$rflysat\" merge \"${inputs[@]}\" --out \"$results/merged\""));
    assert!(merge.contains("\"$rflysat\" report \"$results/merged/results.json\""));
}

#[test]
fn the_demo_campaign_in_the_configmap_is_valid_and_expands_to_six_cases() {
    let cm = yaml("deploy/kubernetes/campaign-configmap.yaml");
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("campaign.yaml");
    std::fs::write(&file, str_at(&cm, "/data/campaign.yaml")).unwrap();
    let bin = env!("CARGO_BIN_EXE_rflysat");
    let o = std::process::Command::new(bin)
        .arg("validate")
        .arg(&file)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let o = std::process::Command::new(bin)
        .args(["cases", "--json"])
        .arg(&file)
        .output()
        .unwrap();
    let cases: Value = serde_json::from_slice(&o.stdout).unwrap();
    let cases = cases
        .as_array()
        .or_else(|| cases["cases"].as_array())
        .expect("a case list");
    assert_eq!(cases.len(), 6);
}
