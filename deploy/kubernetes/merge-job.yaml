# Merge the shards and gate. Apply it once the shards Job has finished (Complete, or Failed
# because some index broke a gate), see README.md. It checks that the SHARDS shard directories
# /results/shard-0 .. shard-(SHARDS-1) all hold a results.json, merges them (keep-worst, flaky marked) into /results/merged, writes the
# reports there (junit.xml, report.html, FMEA, certification report) and exits with the merge's
# gate code:
#   0  every gate held
#   1  a gate failed                 -> FailJob, not retried (the reports are still written)
#   2  invalid input (mixed campaigns, a damaged results file) -> FailJob
#   3  infrastructure (a shard's results missing, rig errors left, I/O) -> Count: retried
apiVersion: batch/v1
kind: Job
metadata:
  name: rflysat-merge
  labels:
    app.kubernetes.io/name: rflysat
    app.kubernetes.io/component: merge
spec:
  backoffLimit: 2
  podFailurePolicy:
    rules:
      - action: Ignore
        onPodConditions: [{type: DisruptionTarget}]
      - action: FailJob
        onExitCodes: {containerName: rflysat, operator: In, values: [1, 2]}
      - action: Count
        onExitCodes: {containerName: rflysat, operator: In, values: [3]}
  ttlSecondsAfterFinished: 86400
  template:
    metadata:
      labels:
        app.kubernetes.io/name: rflysat
        app.kubernetes.io/component: merge
    spec:
      restartPolicy: Never
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
      containers:
        - name: rflysat
          image: rflysat:0.1.0
          imagePullPolicy: IfNotPresent
          env:
            - name: SHARDS
              value: "4"                # = spec.completions of shards-job.yaml
          command: ["/bin/sh", "-c"]
          # The report is written whatever the gate says (a failed gate is when it is needed
          # most), so `merge && report` would not do; the merge's code is the pod's.
          args:
            - |
              set -u
              # Exactly shard-0 .. shard-(SHARDS-1): directories left by a run with another N
              # are not merged in.
              set --
              missing=0
              i=0
              while [ "$i" -lt "$SHARDS" ]; do
                if [ ! -f "/results/shard-$i/results.json" ]; then
                  echo "rflysat: infrastructure: /results/shard-$i/results.json is missing (shard $((i+1))/$SHARDS did not finish)" >&2
                  missing=1
                fi
                set -- "$@" "/results/shard-$i"
                i=$((i+1))
              done
              [ "$missing" -eq 0 ] || exit 3
              rflysat merge "$@" --out /results/merged
              code=$?
              if [ -f /results/merged/results.json ]; then
                rflysat report /results/merged/results.json || [ $? -eq 1 ] || exit 3
              fi
              case "$code" in
                0) echo "rflysat: gate passed" ;;
                1) echo "rflysat: gate FAILED (exit 1), see the FAIL lines above and /results/merged/report.html" ;;
                2) echo "rflysat: invalid input (exit 2)" ;;
                3) echo "rflysat: infrastructure error (exit 3): rig errors remain or I/O failed" ;;
              esac
              exit "$code"
          resources:
            requests: {cpu: 500m, memory: 256Mi}
            limits: {memory: 1Gi}
          volumeMounts:
            - {name: results, mountPath: /results}
      volumes:
        - name: results
          persistentVolumeClaim: {claimName: rflysat-results}
