# The documentation site: mkdocs-material + mkdocstrings (the diffrax/optimistix stack).
#   pip install -e ".[docs]"
#   mkdocs build --strict      # or: mkdocs serve
site_name: jaxentry
site_description: Differentiable JAX solvers (exact and series) for planar atmospheric entry with variable lift and drag.
docs_dir: docs
site_dir: site
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.suggest
    - toc.follow
  palette:
    - scheme: default
      primary: indigo
      toggle:
        icon: material/brightness-7
        name: Dark mode
    - scheme: slate
      primary: indigo
      toggle:
        icon: material/brightness-4
        name: Light mode

# docs/hooks.py adds ../notebooks/*.ipynb to the site (they live outside docs_dir)
hooks:
  - docs/hooks.py
exclude_docs: |
  hooks.py
  griffe_roles.py
watch:
  - src
  - notebooks

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.superfences
  - pymdownx.highlight:
      anchor_linenums: true
  - pymdownx.inlinehilite
  - pymdownx.arithmatex:
      generic: true

extra_javascript:
  - javascripts/mathjax.js
  - https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js

plugins:
  - search
  - mkdocs-jupyter:
      include: ["*.ipynb"]
      execute: false
      include_source: true
      cache: false
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            extensions:
              - docs/griffe_roles.py:SphinxRoles
            docstring_style: google
            docstring_options:
              warn_unknown_params: false
              warn_missing_types: false
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            show_symbol_type_heading: true
            show_symbol_type_toc: true
            members_order: [__all__, source]
            heading_level: 2
            filters: ["!^_"]
            show_signature_annotations: false
            separate_signature: true
            merge_init_into_class: true
            show_if_no_docstring: false

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Physics: physics.md
  - Studies:
      - Sweeps: sweeps.md
      - Corridors: corridors.md
      - Fitting and optimising lift programs: fitting.md
      - Sensitivities and Monte Carlo: sensitivities.md
  - 3-DOF entry: three-dof.md
  - Closed-loop guidance: guidance.md
  - Large runs, streamed and distributed: cluster.md
  - Benchmarks: benchmarks.md
  - Notebooks:
      - Paper reproduction: notebooks/01_paper_reproduction.ipynb
      - Corridor sweeps: notebooks/02_corridor_sweeps.ipynb
      - Lift-program fit: notebooks/03_lift_program_fit.ipynb
      - Sensitivity: notebooks/04_sensitivity.ipynb
      - 3-DOF Mars entry: notebooks/05_three_dof.ipynb
      - Guided Monte Carlo: notebooks/06_guided_monte_carlo.ipynb
  - Guides:
      - The paper's conventions: paper-conventions.md
      - Extending jaxentry: extending.md
  - Developer:
      - Architecture: architecture.md
  - API reference:
      - Overview: api/index.md
      - Solvers: api/solvers.md
      - Results: api/results.md
      - Models: api/models.md
      - Studies: api/studies.md
      - Options, limits and statuses: api/options.md
      - jaxentry.aero: api/aero.md
      - jaxentry.atmosphere: api/atmosphere.md
      - jaxentry.planets: api/planets.md
      - jaxentry.programs: api/programs.md
      - jaxentry.guidance: api/guidance.md
      - jaxentry.heating: api/heating.md
      - jaxentry.dispersions: api/dispersions.md
      - jaxentry.paper: api/paper.md
      - jaxentry.approximations: api/approximations.md
      - jaxentry.problems: api/problems.md
      - jaxentry.plot: api/plot.md
