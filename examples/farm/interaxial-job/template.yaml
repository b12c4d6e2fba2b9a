# An Open Job Description job template (https://github.com/OpenJobDescription/openjd-specifications)
# that runs an Interaxial pipeline file over a frame range, one task per chunk of frames.
# This folder is a Deadline Cloud job bundle (`template.yaml` inside it); run it locally with
# openjd-cli:
#
#   openjd run examples/farm/interaxial-job/template.yaml \
#       -p Graph=/shots/shot010/interaxial.toml -p Frames=1001-1100 -p ChunkSize=10
#
# Each task runs
#   interaxial run GRAPH --frames FRAMES --chunk START-END --skip-existing --keep-going --report …
# A task whose frame fails still renders the rest of its chunk, then exits 1 so that the
# engine retries it; the retry skips the frames whose outputs exist and clears what a killed
# attempt left staged. A bad pipeline file exits 2: a retry cannot fix it.
specificationVersion: 'jobtemplate-2023-09'
extensions:
  - TASK_CHUNKING
name: Interaxial stereo shot
description: >-
  Runs an Interaxial pipeline file over a frame range, one task per chunk of frames. A retried
  task finishes its chunk without redoing complete frames.
parameterDefinitions:
  - name: Graph
    type: PATH
    objectType: FILE
    dataFlow: IN
    description: >-
      The Interaxial pipeline file (TOML). Its relative paths (plates, outputs) are relative to
      its own folder, which the workers must see.
    userInterface:
      control: CHOOSE_INPUT_FILE
      label: Pipeline file
      fileFilters:
        - label: Interaxial pipeline files
          patterns: ['*.toml']
  - name: Frames
    type: STRING
    minLength: 1
    description: >-
      Frames to render, replacing the pipeline file's own range: 1001-1100, 1-100:2 (every
      second frame), 1,5,10-20, negative frames (-10--1).
    userInterface:
      label: Frames
  - name: ChunkSize
    type: INT
    default: 10
    minValue: 1
    description: Frames per task.
    userInterface:
      label: Frames per task
  - name: Threads
    type: INT
    default: 0
    minValue: 0
    description: >-
      Worker threads per task; 0 = RAYON_NUM_THREADS, else CUE_THREADS, else one per core the
      task may use.
    userInterface:
      label: Threads per task
  - name: ReportDir
    type: PATH
    objectType: DIRECTORY
    dataFlow: OUT
    default: reports
    description: >-
      Where each task writes its JSON report (interaxial-START-END.json: chunk, skipped
      frames, per-frame and per-node timings, failures).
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
  - name: Render
    parameterSpace:
      taskParameterDefinitions:
        - name: Frame
          type: CHUNK[INT]
          range: '{{Param.Frames}}'
          chunks:
            defaultTaskCount: '{{Param.ChunkSize}}'
            # Chunks are START-END ranges, which also name the reports.
            rangeConstraint: CONTIGUOUS
    script:
      actions:
        onRun:
          command: '{{Param.Interaxial}}'
          args:
            - run
            - '{{Param.Graph}}'
            - --frames
            - '{{Param.Frames}}'
            - --chunk
            - '{{Task.Param.Frame}}'
            - --threads
            - '{{Param.Threads}}'
            - --skip-existing
            - --keep-going
            - --report
            - '{{Param.ReportDir}}/interaxial-{{Task.Param.Frame}}.json'
