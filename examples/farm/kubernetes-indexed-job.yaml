# A Kubernetes Indexed Job that renders frames 1001-1100 of an Interaxial pipeline file in 10
# chunks of 10 frames. Each pod turns its JOB_COMPLETION_INDEX into a chunk: index i renders
# FIRST_FRAME + i*CHUNK_SIZE … + CHUNK_SIZE-1 (frames past the end of --frames are left out).
#
# A pod that exits 1 (a frame failed) is retried on the same index, up to backoffLimitPerIndex
# times; --skip-existing makes the retry finish the chunk without redoing complete frames and
# clears what a killed pod left staged. Exit code 2 (a bad pipeline file or option) fails the
# whole Job at once: no retry can fix it. A pod evicted by the cluster is retried for free.
#
#   kubectl apply -f kubernetes-indexed-job.yaml
#
# A retarget renders the same way: kubernetes-retarget-plan.yaml saves the pipeline that
# applies one plan to the whole shot (/shots/shot010/retarget.toml), and this Job, with that
# file in place of interaxial.toml, renders it in chunks.
#
# The image must contain `interaxial`; /shots is storage that every pod sees (plates, outputs,
# reports). Threads: rayon uses the CPUs of the pod's limit (cgroup quota); RAYON_NUM_THREADS
# below says it explicitly.
apiVersion: batch/v1
kind: Job
metadata:
  name: interaxial-shot010
spec:
  completionMode: Indexed
  completions: 10
  parallelism: 10
  backoffLimitPerIndex: 2
  podFailurePolicy:
    rules:
      - action: FailJob
        onExitCodes:
          containerName: interaxial
          operator: In
          values: [2]
      - action: Ignore
        onPodConditions:
          - type: DisruptionTarget
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: interaxial
          image: registry.example.com/interaxial:latest
          resources:
            requests: { cpu: "4", memory: 8Gi }
            limits: { cpu: "4", memory: 8Gi }
          env:
            - { name: FRAMES, value: "1001-1100" }
            - { name: FIRST_FRAME, value: "1001" }
            - { name: CHUNK_SIZE, value: "10" }
            - { name: RAYON_NUM_THREADS, value: "4" }
          command: ["/bin/sh", "-c"]
          args:
            - |
              start=$((FIRST_FRAME + JOB_COMPLETION_INDEX * CHUNK_SIZE))
              end=$((start + CHUNK_SIZE - 1))
              exec interaxial run /shots/shot010/interaxial.toml --frames "$FRAMES" \
                --chunk "$start-$end" --threads 0 --skip-existing --keep-going \
                --report "/shots/shot010/reports/interaxial-$start-$end.json"
          volumeMounts:
            - { name: shots, mountPath: /shots }
      volumes:
        - name: shots
          persistentVolumeClaim: { claimName: shots }
