# A Kubernetes Indexed Job that renders one frame in 32 parts, at most 8 at a time, into a
# shared volume; once it is complete, merge.yaml joins the parts:
#
#   kubectl create configmap rayq-scene --from-file=scene.scene
#   kubectl apply -f examples/distributed/job.yaml
#   kubectl wait --for=condition=complete --timeout=2h job/rayq-frame
#   kubectl apply -f examples/distributed/merge.yaml
#
# The image is any image with the rayq binary on its PATH; every pod must run the same version.
# Exit 1 means the scene has errors: retrying cannot help, so the pod failure policy fails the
# whole Job at once. Exit 2 (usage or I/O) is retried, each index up to twice; pods lost to a
# drained node are rescheduled without counting.
apiVersion: batch/v1
kind: Job
metadata:
  name: rayq-frame
spec:
  completionMode: Indexed
  completions: 32
  parallelism: 8
  backoffLimitPerIndex: 2
  podFailurePolicy:
    rules:
      - action: FailJob
        onExitCodes:
          containerName: rayq
          operator: In
          values: [1]
      - action: Ignore
        onPodConditions:
          - type: DisruptionTarget
  template:
    spec:
      # The pod failure policy needs pods that are not restarted in place.
      restartPolicy: Never
      containers:
        - name: rayq
          image: registry.example.com/rayq:0.1.0
          command:
            - sh
            - -c
            - >-
              exec rayq render /scene/scene.scene --tile "$JOB_COMPLETION_INDEX/32" --quiet
              -o "/parts/part$JOB_COMPLETION_INDEX.exr"
          resources:
            requests:
              cpu: "8"
              memory: 1Gi
          volumeMounts:
            - name: scene
              mountPath: /scene
              readOnly: true
            - name: parts
              mountPath: /parts
      volumes:
        - name: scene
          configMap:
            name: rayq-scene
        - name: parts
          # A ReadWriteMany claim (NFS, CephFS, a cloud file store) that every pod can write.
          persistentVolumeClaim:
            claimName: rayq-parts
