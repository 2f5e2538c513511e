# Jupyter Book 1 configuration for the hrl replication book.
# Build from the repository root, warnings as errors:
#   jupyter-book build --all -W .
# The build must work offline: no launch buttons, no repository links, no external resources.
# MathJax is served from the build itself (sphinx-mathjax-offline), and _ext/offline_html.py
# switches off the unused thebe scripts that Jupyter Book always loads.
# tests/test_book_html.py opens every built page in headless Chromium and fails on any console
# error, failed request, broken image or link, or TeX left unrendered.

title: "hrl: Practical Hierarchical RL in Continuous Domains, replicated"
author: The hrl replication

# The repository root also holds README.md, data/, tests/, the library and CI scripts:
# build only the pages listed in _toc.yml, and keep Sphinx out of everything else.
only_build_toc_files: true
exclude_patterns:
  - _build
  - .venv*
  - data
  - tests
  - hrl
  - hrl.egg-info
  - .ci
  - benchmarks
  - "**.ipynb_checkpoints"
  - .pytest_cache
  - .ruff_cache
  - "**/.pytest_cache"
  - constraints.txt
  - README.md
  - _ext
  # Notebooks that jupytext writes beside a chapter when it is rerun on its own (README).
  - "book/*.ipynb"

# Every chapter is a MyST text notebook that loads cached results from data/ and plots them.
# Execute them all on every build; a cell that raises fails the build.
execute:
  execute_notebooks: force
  allow_errors: false
  timeout: 600
  stderr_output: show
  run_in_temp: false

parse:
  myst_enable_extensions:
    - amsmath
    - dollarmath
    - colon_fence
    - deflist
    - substitution

bibtex_bibfiles:
  - book/references.bib

# Offline: no Binder/JupyterHub/Colab/Thebe launch buttons and no repository links.
launch_buttons:
  notebook_interface: classic
  binderhub_url: ""
  jupyterhub_url: ""
  colab_url: ""
  thebe: false

repository:
  url: ""
  path_to_book: ""
  branch: main

html:
  use_repository_button: false
  use_issues_button: false
  use_edit_page_button: false
  use_multitoc_numbering: true
  # Declared, so that browsers do not ask for a /favicon.ico that is not there.
  favicon: _ext/favicon.svg
  home_page_in_navbar: true
  extra_footer: ""
  comments:
    hypothesis: false
    utterances: false

latex:
  # sphinx-jupyterbook-latex switches Sphinx's figure numbering (numfig) back on for every
  # builder, HTML included, which puts "Fig. 2.1" before the thesis's own numbers in the
  # captions; the book is not built as a PDF, so it is off.
  use_jupyterbook_latex: false
  latex_documents:
    targetname: hrl.tex
  # Its LaTeX extension switches Sphinx's figure numbering back on (for every builder), which
  # would put "Fig. 3.5" before our "Figure 3.4." The book is built as HTML only.
  use_jupyterbook_latex: false

sphinx:
  # MathJax 3 (tex-chtml, with its fonts) copied into _build/html/_static/mathjax.
  extra_extensions:
    - sphinx-mathjax-offline
  local_extensions:
    offline_html: _ext
    cache_errors: _ext
  config:
    # A chapter that fails shows its traceback in the build's output; _ext/cache_errors.py cuts
    # a cache's refusal down to its lines, one per failing cache, each with its fix.
    nb_execution_show_tb: true
    bibtex_reference_style: label
    bibtex_default_style: alpha
    # Equations: numbered per chapter ("(2.1)") in numbered chapters; refer with {eq}`label`.
    math_numfig: true
    # Figures and tables carry the thesis's numbers, written in their captions ("Figure 2.3." is
    # thesis Fig. 2.3), not Sphinx's count of them; ours that the thesis lacks are lettered
    # ("Figure 2.A"). Labels: fig-2-3 / tab-2-3 for the thesis's, fig-2-a / tab-2-a for ours.
    # Refer to them with {ref}`Figure 2.3 <fig-2-3>`; {numref} is not used.
    numfig: false
    # Markdown that a cell displays (our tables) is rendered with MyST, which knows tables.
    nb_render_markdown_format: myst
    numfig_secnum_depth: 1
    html_show_copyright: false
    # The theme's colour mode follows the reader's system; left empty, the theme's script
    # reports "invalid theme mode" in the console.
    html_context:
      default_mode: auto
    # Our few style rules (tables fit their column).
    html_static_path: ["book/_static"]
    html_css_files: ["hrl.css"]
