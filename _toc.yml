format: jb-book
root: book/intro
parts:
  - caption: Getting started
    chapters:
      - file: book/notation
      - file: book/parameters
  - caption: Chapters
    chapters:
      - file: notebooks/01_equations_of_motion
      - file: notebooks/02_joint_pid
      - file: notebooks/03_task_space_trajectories
      - file: notebooks/04_task_space_pi
      - file: notebooks/05_obstacle_avoidance
  - caption: Back matter
    chapters:
      - file: book/reproduction
      - file: book/api
      - file: book/references
