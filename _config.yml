# Book settings (jupyter-book 1.x). tools/build_book.py adds the offline assets and, when
# REPO_URL is given to make, the repository and launch buttons.
title: "The Two-Link Arm"
author: "the twolink-book contributors"
copyright: "2026"
logo: book/_images/logo.svg
only_build_toc_files: true
exclude_patterns: [_build, .venv, _assets, "**.ipynb_checkpoints", README.md, tests, benchmarks]

execute:
  execute_notebooks: force
  timeout: 600
  allow_errors: false

parse:
  myst_enable_extensions: [amsmath, dollarmath, colon_fence, deflist, linkify, substitution]

bibtex_bibfiles:
  - references.bib

repository:
  url: https://github.com/twolink-book/twolink-book  # replaced by REPO_URL at build time
  branch: main

html:
  favicon: book/_images/favicon.svg
  use_repository_button: false
  use_issues_button: false
  use_edit_page_button: false
  use_download_button: true
  use_fullscreen_button: true
  home_page_in_navbar: true

sphinx:
  extra_extensions:
    - sphinx.ext.autodoc
    - sphinx.ext.napoleon
  local_extensions:
    twolink_sphinx: tools/
  config:
    html_context:
      default_mode: auto  # pydata-sphinx-theme reads it; unset, every page logs "invalid theme mode"
    nb_execution_raise_on_error: true
    nb_execution_show_tb: true
    nb_merge_streams: true
    nb_render_markdown_format: gfm  # Markdown outputs (tables from twolink.tables) render as tables
    numfig: true
    math_numfig: true
    math_eqref_format: "({number})"
    bibtex_reference_style: author_year
    html_show_copyright: false
    suppress_warnings: ["mystnb.unknown_mime_type"]
    nitpick_ignore_regex: [["py:class", ".*"], ["py:obj", ".*"], ["py:exc", ".*"], ["py:func", ".*"], ["py:mod", ".*"], ["py:meth", ".*"], ["py:data", ".*"], ["py:attr", ".*"]]
    autodoc_member_order: bysource
    autodoc_typehints: description
    napoleon_numpy_docstring: true
    napoleon_google_docstring: false
    napoleon_use_rtype: false
