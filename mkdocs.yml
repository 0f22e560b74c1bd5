# The documentation site: pip install -e '.[docs]' && mkdocs serve (or mkdocs build --strict, as CI does).
site_name: snake_gym
site_description: A MuJoCo snake robot climbing poles and pipes, with gait-based compliant control and Gymnasium environments for learned controllers
repo_name: snake_gym
docs_dir: docs
strict: true
exclude_docs: |
  hooks/
theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight
markdown_extensions:
  - tables
  - admonition
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
validation:
  omitted_files: info
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            docstring_options:
              # the docstrings give types in the signatures' annotations, not beside each argument
              warn_missing_types: false
            extensions:
              - docs/hooks/sphinx_roles.py:SphinxRoles
            members_order: source
            filters: ["!^_"]
            show_root_heading: true
            show_root_full_path: true
            show_source: false
            show_submodules: false
            show_if_no_docstring: false
            merge_init_into_class: true
            separate_signature: true
            heading_level: 2
nav:
  - Home: index.md
  - Tasks:
      - The environments: tasks/index.md
      # tasks: written by scripts/docs_pages.py from the registry
      - PoleClimb: tasks/PoleClimb.md
      - PoleTransition: tasks/PoleTransition.md
      - PoleTaper: tasks/PoleTaper.md
      - PoleHeld: tasks/PoleHeld.md
      - PoleWidening: tasks/PoleWidening.md
      - PoleWideningTaper: tasks/PoleWideningTaper.md
      - PipeClimb: tasks/PipeClimb.md
      - PipeTransition: tasks/PipeTransition.md
      - PipeWidening: tasks/PipeWidening.md
      - PoleFamily: tasks/PoleFamily.md
      # tasks: end
  - Results:
      - The protocol: protocol.md
      - The comparison: comparison.md
      - Fixed baselines over runs: fixed-baselines.md
      - The generalist: generalist.md
      - The scheduled rho: scheduled-rho.md
      - The paper's experiments: paper.md
      - Inside a pipe: pipe.md
      - Robustness and faults: robustness.md
      - Speed: speed.md
      - Reproducibility: reproducibility.md
      - Result tables:
          - The headline comparison: evaluation/headline/summary.md
          - Every policy, 10 seeds: evaluation/summary.md
          - Every policy, 50 seeds: evaluation/full/summary.md
          - The generalist beside the best fixed rho: evaluation/family_ppo/summary.md
          - The pipe tasks: evaluation/pipe/summary.md
          - Fixed baselines over runs: evaluation/fixed_baselines.md
          - The generalist over runs: evaluation/generalist.md
          - The generalist held out: evaluation/generalist_held_out.md
          - The learners' campaign (issue 38): evaluation/campaign.md
          - Robustness: evaluation/robustness.md
          - Sensor faults: evaluation/sensor_faults.md
          - snake_gym.stats against rliable: evaluation/check_rliable.md
          - A sweep of 2 seeds x 2 tasks: sweeps/ppo_2x2/summary.md
  - Using it:
      - Training: training.md
      - Sweeps on Ray: sweeps.md
      - The estimator and offline logs: estimator.md
      - The simulated robot: simulator.md
      - Conventions: conventions.md
      - Layout: layout.md
      - Maintaining: maintaining.md
  - Method notes: method.md
  - Sources: sources.md
  - API reference:
      - Environments: api/envs.md
      - Simulation: api/simulation.md
      - Gait, kinematics and control: api/gait.md
      - Estimation: api/estimation.md
      - Evaluation and results: api/evaluation.md
      - The comparison over runs: api/comparison.md
      - Learning: api/learning.md
      - Sweeps: api/sweep.md
      - Baselines: api/baselines.md
