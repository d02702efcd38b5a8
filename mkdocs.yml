site_name: orbits
site_description: Periodic orbits of piecewise-linear, hybrid and Filippov systems, found exactly
docs_dir: docs
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - toc.follow

nav:
  - Home: index.md
  - Modelling guide: modelling.md
  - Tutorials:
      - Shen & Wang, critical dead-zone: tutorials/shen_wang.md
      - Ruderman, no limit cycle: tutorials/ruderman.md
      - Kollár & Stépán, continuous and sampled: tutorials/kollar_stepan.md
      - Forced systems and the strobe: tutorials/forced.md
      - Continuation, events, codim-2, branch switching: tutorials/continuation.md
      - Census, what it searches: tutorials/census.md
      - From python-control, describing functions: tutorials/python_control.md
  - Command line: cli.md
  - API reference:
      - Overview: api/index.md
      - Systems: api/system.md
      - Finding orbits: api/find.md
      - Simulation and motion: api/simulate.md
      - Continuation: api/continuation.md
      - Codim-2 curves: api/codim2.md
      - Census: api/census.md
      - Charts: api/charts.md
      - Maps and sampled data: api/maps.md
      - Control loops: api/control.md
      - Errors: api/errors.md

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
  - pymdownx.tabbed:
      alternate_style: true

plugins:
  - search
  - markdown-exec
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            show_source: false
            members_order: source
            show_root_heading: true
            show_root_full_path: false
            show_symbol_type_heading: true
            show_signature_annotations: true
            separate_signature: true
            merge_init_into_class: true
            filters: ["!^_"]
            heading_level: 2
