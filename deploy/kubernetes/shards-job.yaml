# The campaign as an Indexed Job: pod i (JOB_COMPLETION_INDEX = 0 .. N-1) flies shard i+1 of N
# and writes /results/shard-i on the shared volume. N is `completions`, and SHARDS below must
# equal it (tests/report/scaleout_deploy.rs checks that they agree).
#
# Exit codes of `rflysat run` and what the Job does with them (podFailurePolicy):
#   0  every gate held                 -> index succeeded
#   1  a gate failed (results written) -> FailIndex: the index is failed and NOT retried (the
#                                         flight is deterministic, a retry gives the same
#                                         verdict); the other indexes run on; merge-job.yaml
#                                         then applies the gate to the merged results
#   2  invalid input (bad campaign)    -> FailJob: every shard would fail the same way
#   3  infrastructure (I/O, rig, link) -> Count: retried, up to backoffLimitPerIndex per index
#   pod evicted or preempted           -> Ignore: rescheduled without counting a failure
# backoffLimitPerIndex needs Kubernetes 1.29 or newer (on by default since 1.29, GA in 1.33).
apiVersion: batch/v1
kind: Job
metadata:
  name: rflysat-shards
  labels:
    app.kubernetes.io/name: rflysat
    app.kubernetes.io/component: shard
spec:
  completionMode: Indexed
  completions: 4
  # How many shards fly at once; lower it to share the cluster, the results do not change.
  parallelism: 4
  backoffLimitPerIndex: 2
  podFailurePolicy:
    rules:
      - action: Ignore
        onPodConditions: [{type: DisruptionTarget}]
      - action: FailIndex
        onExitCodes: {containerName: rflysat, operator: In, values: [1]}
      - action: FailJob
        onExitCodes: {containerName: rflysat, operator: In, values: [2]}
      - action: Count
        onExitCodes: {containerName: rflysat, operator: In, values: [3]}
      # Any other exit (137 out of memory, a crash) is counted as well, i.e. retried.
  # Fail the whole Job if it takes longer than this (a hung rig, an undersized cluster).
  activeDeadlineSeconds: 21600
  ttlSecondsAfterFinished: 86400
  template:
    metadata:
      labels:
        app.kubernetes.io/name: rflysat
        app.kubernetes.io/component: shard
    spec:
      # Required by podFailurePolicy: a failed container fails its pod, the Job decides.
      restartPolicy: Never
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
      containers:
        - name: rflysat
          image: rflysat:0.1.0          # built from deploy/Dockerfile and pushed to your registry
          imagePullPolicy: IfNotPresent
          env:
            - name: SHARDS
              value: "4"                # = spec.completions
          command: ["/bin/sh", "-c"]
          # Each shard starts from scratch (no --resume): a retry after exit 3 re-flies the whole
          # shard, including cases an earlier attempt recorded as rig errors.
          args:
            - >-
              exec rflysat run /campaign/campaign.yaml
              --shard $((JOB_COMPLETION_INDEX+1))/$SHARDS
              --out /results/shard-$JOB_COMPLETION_INDEX
              --jobs 2 --quiet
          resources:
            requests: {cpu: "2", memory: 256Mi}
            limits: {memory: 1Gi}
          volumeMounts:
            - {name: campaign, mountPath: /campaign, readOnly: true}
            - {name: results, mountPath: /results}
      volumes:
        - name: campaign
          configMap: {name: rflysat-campaign}
        - name: results
          persistentVolumeClaim: {claimName: rflysat-results}
