site_name: tamp-imagine
site_description: Task-and-motion planning with a learned goal sampler (UR5 block stacking, navigation)
docs_dir: docs
strict: true
nav:
  - Home: index.md
  - Installing: installing.md
  - Usage: usage.md
  - Problem files: problem-files.md
  - Robots (UR5, Panda, your own): robots.md
  - drake-tamp blocks worlds: blocksworld.md
  - Physics verification: physics.md
  - PDDL planning: pddl.md
  - Closed-loop execution: closed-loop.md
  - Robot export: robot_export.md
  - Learned models: learned-models.md
  - Fine-tuning to your scenes: fine-tuning.md
  - Navigation: navigation.md
  - Benchmarks: benchmarks.md
  - API reference: api.md
  - Layout: layout.md
  - Architecture: ../ARCHITECTURE.md
  - Model cards:
      - Stacking, grid model: ../learned/weights/MODEL_CARD.md
      - Stacking evaluation: ../learned/weights/eval.md
      - Stacking, prompted: ../learned/weights/stack_prompted/MODEL_CARD.md
      - Stacking (default), prompted, hue-augmented: ../learned/weights/stack_hue/MODEL_CARD.md
      - Stacking, wider user scenes: ../learned/weights/stack_broad/MODEL_CARD.md
      - Prompted, stack_obstacle evaluation: ../learned/weights/stack_prompted/eval_obstacle.md
      - Prompted, stack_random evaluation: ../learned/weights/stack_prompted/eval_random.md
      - Hue-augmented, stack_obstacle evaluation: ../learned/weights/stack_hue/eval_obstacle.md
      - Hue-augmented, stack_random evaluation: ../learned/weights/stack_hue/eval_random.md
      - Navigation: ../learned/weights/navigate/MODEL_CARD.md
      - Navigation evaluation: ../learned/weights/navigate/eval.md
theme:
  name: mkdocs
exclude_docs: |
  /hooks.py
# The pages link to files outside docs/ (ARCHITECTURE.md, the model cards in learned/weights/):
# the hook adds them to the site where those links point, so links stay valid on the repository too.
hooks:
  - docs/hooks.py
markdown_extensions:
  - toc:
      permalink: true
  - tables
  - fenced_code
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: sphinx
            show_source: false
            show_root_heading: true
            members_order: source
            show_if_no_docstring: true   # dataclass fields (Refinement.ok, .reason, ...) are listed too
            filters: ["!^_"]
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
