# A Kubernetes Job that plans a retarget of frames 1001-1100 once over the whole shot (one
# baseline scale and vergence shift, so the depth does not breathe) and saves the pipeline
# that applies it; the Indexed Job beside this file then renders that pipeline in chunks:
#
#   kubectl apply -f kubernetes-retarget-plan.yaml
#   kubectl wait --for=condition=complete job/interaxial-shot010-plan
#   # kubernetes-indexed-job.yaml with /shots/shot010/retarget.toml as its pipeline file
#   kubectl apply -f kubernetes-indexed-job.yaml
#
# Exit code 2 (a bad option, or a budget that cannot be met: the log says what is possible)
# fails the Job at once; anything else is retried up to backoffLimit times.
apiVersion: batch/v1
kind: Job
metadata:
  name: interaxial-shot010-plan
spec:
  backoffLimit: 2
  podFailurePolicy:
    rules:
      - action: FailJob
        onExitCodes:
          containerName: interaxial
          operator: In
          values: [2]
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
            - { name: RAYON_NUM_THREADS, value: "4" }
          command:
            - interaxial
            - retarget
            - --left
            - /shots/shot010/left.####.exr
            - --right
            - /shots/shot010/right.####.exr
            - --match
            - --frames
            - "1001-1100"
            - --source-width
            - "12"
            - --source-distance
            - "15"
            - --target-width
            - "1.44"
            - --target-distance
            - "3"
            - --out-left
            - /shots/shot010/tv/left.####.exr
            - --out-right
            - /shots/shot010/tv/right.####.exr
            - --save-pipeline
            - /shots/shot010/retarget.toml
          volumeMounts:
            - { name: shots, mountPath: /shots }
      volumes:
        - name: shots
          persistentVolumeClaim: { claimName: shots }
