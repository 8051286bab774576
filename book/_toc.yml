# Table of contents (https://jupyterbook.org/en/stable/structure/toc.html).
# Only files listed here are built (only_build_toc_files: true).
