# An Open Job Description job template (https://github.com/OpenJobDescription/openjd-specifications)
# that retargets a stereo shot to a target screen: one task computes the plan over the whole
# shot (one baseline scale and vergence shift, so the depth does not breathe) and saves the
# pipeline that applies it, then one task per chunk of frames renders that pipeline. This
# folder is a Deadline Cloud job bundle; run it locally with openjd-cli:
#
#   openjd run examples/farm/interaxial-retarget-job/template.yaml --step Render --run-dependencies \
#       -p Left=/shots/shot010/left.####.exr -p Right=/shots/shot010/right.####.exr \
#       -p Frames=1001-1100 -p ChunkSize=10 \
#       -p SourceWidth=12 -p SourceDistance=15 -p TargetWidth=1.44 -p TargetDistance=3 \
#       -p OutLeft=/shots/shot010/tv/left.####.exr -p OutRight=/shots/shot010/tv/right.####.exr \
#       -p Pipeline=/shots/shot010/retarget.toml
#
# The plan task runs
#   interaxial retarget --left L --right R --match --frames FRAMES … --save-pipeline PIPELINE
# (it prints the plan, which the saved file repeats at its top); each render task runs
#   interaxial run PIPELINE --chunk START-END --skip-existing --keep-going --report …
# with the exit codes of the render-farm template beside this one (1: retry, 2: fix the job).
# Paths are absolute: the tasks run in a session folder of their own.
specificationVersion: 'jobtemplate-2023-09'
extensions:
  - TASK_CHUNKING
name: Interaxial retarget
description: >-
  Retargets a stereo shot to a target screen: the plan is computed once over the shot, then
  chunks of frames apply it.
parameterDefinitions:
  - name: Left
    type: STRING
    minLength: 1
    description: The left views, an absolute frame pattern (/shots/shot010/left.####.exr).
    userInterface:
      label: Left views
  - name: Right
    type: STRING
    minLength: 1
    description: The right views, an absolute frame pattern.
    userInterface:
      label: Right views
  - name: Frames
    type: STRING
    minLength: 1
    description: The shot's frames (1001-1100); the plan's percentiles are taken over all of them.
    userInterface:
      label: Frames
  - name: ChunkSize
    type: INT
    default: 10
    minValue: 1
    description: Frames per render task.
    userInterface:
      label: Frames per task
  - name: SourceWidth
    type: FLOAT
    minValue: 0.01
    description: Width of the screen the shot was made for, metres.
    userInterface:
      label: Source screen width (m)
  - name: SourceDistance
    type: FLOAT
    minValue: 0.01
    description: Viewing distance of that screen, metres.
    userInterface:
      label: Source viewing distance (m)
  - name: TargetWidth
    type: FLOAT
    minValue: 0.01
    description: Width of the target screen, metres (a 65-inch television is 1.44).
    userInterface:
      label: Target screen width (m)
  - name: TargetDistance
    type: FLOAT
    minValue: 0.01
    description: Viewing distance of the target screen, metres.
    userInterface:
      label: Target viewing distance (m)
  - name: OutLeft
    type: STRING
    minLength: 1
    description: The new left views, an absolute frame pattern.
    userInterface:
      label: New left views
  - name: OutRight
    type: STRING
    minLength: 1
    description: The new right views, an absolute frame pattern.
    userInterface:
      label: New right views
  - name: Pipeline
    type: PATH
    objectType: FILE
    dataFlow: OUT
    description: >-
      Where the plan task saves the pipeline that applies the plan (a pipeline file); every
      render task reads it.
    userInterface:
      control: CHOOSE_OUTPUT_FILE
      label: Pipeline file
  - name: Threads
    type: INT
    default: 0
    minValue: 0
    description: >-
      Worker threads per render task; 0 = RAYON_NUM_THREADS, else CUE_THREADS, else one per
      core the task may use.
    userInterface:
      label: Threads per task
  - name: ReportDir
    type: PATH
    objectType: DIRECTORY
    dataFlow: OUT
    default: reports
    description: Where each render task writes its JSON report (interaxial-START-END.json).
    userInterface:
      control: CHOOSE_DIRECTORY
      label: Report folder
  - name: Interaxial
    type: STRING
    default: interaxial
    minLength: 1
    description: The interaxial executable (a name on the workers' PATH, or a full path).
    userInterface:
      label: interaxial executable
steps:
  - name: Plan
    script:
      actions:
        onRun:
          command: '{{Param.Interaxial}}'
          args:
            - retarget
            - --left
            - '{{Param.Left}}'
            - --right
            - '{{Param.Right}}'
            - --match
            - --frames
            - '{{Param.Frames}}'
            - --source-width
            - '{{Param.SourceWidth}}'
            - --source-distance
            - '{{Param.SourceDistance}}'
            - --target-width
            - '{{Param.TargetWidth}}'
            - --target-distance
            - '{{Param.TargetDistance}}'
            - --out-left
            - '{{Param.OutLeft}}'
            - --out-right
            - '{{Param.OutRight}}'
            - --save-pipeline
            - '{{Param.Pipeline}}'
  - name: Render
    dependencies:
      - dependsOn: Plan
    parameterSpace:
      taskParameterDefinitions:
        - name: Frame
          type: CHUNK[INT]
          range: '{{Param.Frames}}'
          chunks:
            defaultTaskCount: '{{Param.ChunkSize}}'
            rangeConstraint: CONTIGUOUS
    script:
      actions:
        onRun:
          command: '{{Param.Interaxial}}'
          args:
            - run
            - '{{Param.Pipeline}}'
            - --chunk
            - '{{Task.Param.Frame}}'
            - --threads
            - '{{Param.Threads}}'
            - --skip-existing
            - --keep-going
            - --report
            - '{{Param.ReportDir}}/interaxial-{{Task.Param.Frame}}.json'
