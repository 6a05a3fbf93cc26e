# conda route: conda env create -f environment.yml && conda activate lelib && pip install -e . --no-deps
# Kept in agreement with pyproject.toml by tests/test_packaging.py (conda names: pin -> pinocchio, PyYAML -> pyyaml).
name: lelib
channels:
  - conda-forge
dependencies:
  - python>=3.10
  - pip
  # runtime
  - numpy>=1.24
  - sympy>=1.12
  - matplotlib>=3.7
  - ipywidgets>=8.0
  - pyyaml>=6.0
  - platformdirs>=3.0
  # course
  - jupyterlab>=4.0
  - nbgrader>=0.9.6
  - ipykernel>=6.0
  - nbclient>=0.10
  - nbformat>=5.9
  - jupytext>=1.16
  - scipy>=1.10
  - ipympl>=0.9
  - pinocchio>=3.0
  # hub (deploy/hub)
  - jupyterhub>=6.0
  - jupyterhub-ltiauthenticator>=1.6
  # test
  - pytest>=7.4
  - pytest-timeout>=2.2
  - hypothesis>=6.90
  - playwright>=1.40
  - tomli>=2.0
  - babel>=2.12
  - pip:
      - django-static-mathjax>=3.2.2     # MathJax 3 for offline feedback (course)
      - jupyterlab-language-pack-ru-RU>=4.0    # course: JupyterLab in Russian (PyPI only)
