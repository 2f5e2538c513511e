# Table of contents (Jupyter Book 1, sphinx-external-toc "jb-book" format).
# Only the files listed here are built (only_build_toc_files: true in _config.yml).
# The chapters of the replication go in a second, numbered part, so that our chapter N is the
# thesis's chapter N and the ledger stays unnumbered.
format: jb-book
root: book/intro
parts:
  - caption: Reading this replication
    chapters:
      - file: book/scorecard
      - file: book/deviations
      - file: book/reproduction
  - caption: The replication
    numbered: true
    chapters:
      - file: book/ch1_environments
      - file: book/ch2_rl
        sections:
          - file: book/baseline
      - file: book/ch3_options
      - file: book/ch4_discovery
  - caption: Beyond the thesis
    chapters:
      - file: book/sensitivity
  # The thesis's appendices, lettered as the thesis letters them. Not numbered: numbering
  # continues across parts (use_multitoc_numbering), which would give them chapter numbers.
  - caption: Appendices
    chapters:
      - file: book/appendix_a
      - file: book/appendix_b
      - file: book/appendix_c
