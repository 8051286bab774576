# Jupyter Book 1.x configuration (https://jupyterbook.org/en/stable/customize/config.html).
# Build: `make book` (= jupyter-book build --all -W --keep-going book/) -> book/_build/html.
# The build needs no network: no launch buttons, no repository links, no intersphinx.
title: "vbi-oma: indirect bridge OMA from parked cars"
author: vbi-oma contributors
logo: ""
exclude_patterns: [_build, Thumbs.db, .DS_Store, "**.ipynb_checkpoints", "nbval_sanitize.cfg"]
only_build_toc_files: true

execute:
  # Re-execute a notebook only when its code changed (cache in book/_build/.jupyter_cache;
  # `make book` drops that cache when vbi/ or parameters/ change, which jupyter-cache
  # cannot see).  Long simulations are also cached by vbi.cache (.cache/vbi).
  execute_notebooks: cache
  timeout: 1200               # seconds per cell
  allow_errors: false         # a failing cell is a build warning, an error under -W
  stderr_output: remove-warn  # chapters must not write to stderr (use progress=False)
  run_in_temp: false          # cells run in book/, so ../parameters/paper.yaml resolves

parse:
  myst_enable_extensions:
    - amsmath
    - colon_fence
    - dollarmath
    - substitution

bibtex_bibfiles:
  - references.bib

html:
  favicon: _static/favicon.svg   # a browser asks for one: no 404 in the console
  use_edit_page_button: false
  use_repository_button: false
  use_issues_button: false
  use_multitoc_numbering: true
  home_page_in_navbar: true
  extra_footer: ""
  comments:
    hypothesis: false
    utterances: false

launch_buttons:
  notebook_interface: classic
  binderhub_url: ""
  jupyterhub_url: ""
  colab_url: ""
  deepnote_url: ""
  thebe: false

repository:
  url: ""
  path_to_book: book
  branch: main

latex:
  latex_documents:
    targetname: vbi-oma.tex

sphinx:
  # merge the options below into jupyter-book's (html_theme_options keeps its own keys)
  recursive_update: true
  # _ext/vbi_book.py: every script once per page (no console errors from duplicates)
  local_extensions:
    vbi_book: _ext/
  # api.md: the API reference, generated from the package's (numpydoc) docstrings
  extra_extensions:
    - sphinx.ext.autodoc
    - sphinx.ext.napoleon
  config:
    autodoc_member_order: bysource
    autodoc_typehints: signature
    napoleon_numpy_docstring: true
    napoleon_google_docstring: false
    napoleon_use_ivar: true                 # Attributes sections as fields, not duplicate entries
    mathjax_path: mathjax/tex-svg-full.js   # bundled in _static: equations render offline
    nb_render_markdown_format: myst         # Markdown outputs (the chapters' tables) need GFM tables
    bibtex_reference_style: author_year
    html_show_copyright: false
    nb_merge_streams: true
    # one search box: the sidebar's (the theme's header bar would add a second one)
    html_theme_options:
      navbar_persistent: []
    html_context:
      default_mode: auto    # unset, the theme logs "Got invalid theme mode" on a first visit
    # book/_static/vbi.css: tables of vbi.report, wrapped code; figures as SVG
    html_css_files:
      - vbi.css
    nb_mime_priority_overrides:
      - ["html", "image/svg+xml", 0]
