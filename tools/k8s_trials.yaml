# run_trials as a Kubernetes Indexed Job: pod JOB_COMPLETION_INDEX = 0..N-1 runs shard (index + 1)/N into
# /results/shard_<K> of a shared volume; a second Job, created suspended, merges them. docs/trials.md
#
#   kubectl apply -f tools/k8s_trials.yaml
#   kubectl wait --for=condition=complete --timeout=24h job/alandr-trials
#   kubectl patch job alandr-trials-merge --type=merge -p '{"spec":{"suspend":false}}'
#
# N is `completions` and SHARDS (keep them equal); the image holds ROS and the built workspace at /ws (the image
# name and the ReadWriteMany claim alandr-results are this cluster's to choose). run_trials' exit status 1 (a trial
# failed; for the merge also: seeds missing) is reported as success, so that a shard is not run again for it; 2 (bad
# arguments, merge refused) fails the Job at once; anything else (a pod evicted or killed) is retried, and --resume
# continues the shard from its results.json.
apiVersion: batch/v1
kind: Job
metadata:
  name: alandr-trials
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimit: 4
  podFailurePolicy:
    rules:
      - action: FailJob
        onExitCodes:
          operator: In
          values: [2]
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: alandr:latest
          env:
            - name: SHARDS
              value: "8"
            - name: ROS_HOME
              value: /tmp/ros
            - name: TRIAL_ARGS
              value: "--world worlds/scene1.yaml --trials 100 --seed 1 --jobs 2 --rate 3"
          command: ["bash", "-c"]
          args:
            - |
              source /ws/devel/setup.bash
              k=$((JOB_COMPLETION_INDEX + 1))
              rosrun alandr run_trials --shard "${k}/${SHARDS}" --out "/results/shard_${k}" --resume ${TRIAL_ARGS}
              status=$?
              if [ "${status}" -eq 1 ]; then exit 0; fi
              exit "${status}"
          resources:
            requests:
              cpu: "2"
          volumeMounts:
            - name: results
              mountPath: /results
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: alandr-results
---
apiVersion: batch/v1
kind: Job
metadata:
  name: alandr-trials-merge
spec:
  suspend: true
  backoffLimit: 0
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: alandr:latest
          env:
            - name: ROS_HOME
              value: /tmp/ros
          command: ["bash", "-c"]
          args:
            - |
              source /ws/devel/setup.bash
              rosrun alandr run_trials --merge /results/shard_* --out /results/merged
              status=$?
              if [ "${status}" -eq 1 ]; then exit 0; fi
              exit "${status}"
          volumeMounts:
            - name: results
              mountPath: /results
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: alandr-results
