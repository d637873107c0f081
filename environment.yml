# Conda environment mirroring pyproject.toml's pins (tests/test_packaging.py keeps them equal).
# conda env create -f environment.yml && conda activate streetlib
name: streetlib
channels:
  - conda-forge
dependencies:
  - python=3.11
  - pip
  - pip:
      - numpy==2.4.6
      - scipy==1.17.1
      - numba==0.68.1
      - torch==2.13.0
      - matplotlib==3.11.2
      - scikit-image==0.26.0
      - opencv-contrib-python-headless==5.1.0.95
      - osmnx==2.1.2
      - geopandas==1.2.1
      - pandas==3.1.2
      - openpyxl==3.1.5
      - pyogrio==0.13.0
      - pyproj==3.7.2
      - rasterio==1.4.4
      - shapely==2.2.0
      - networkx==3.6.1
      - trimesh==5.2.5
      - mapbox-earcut==2.1.0
      - pyrosm==0.25.0
      - PyYAML==6.0.4
      - tqdm==4.70.1
      - requests==2.34.2
      - papermill==2.7.0
      - jupytext==1.19.8
      - ipykernel==7.4.0
      - nbconvert==7.18.0
      - jupyterlab==4.7.0
      - ipywidgets==8.1.9
      - ipyleaflet==0.20.0
      - voila==0.5.13
      - pytest==9.2.0
      - ruff==0.17.7
      - sknw==0.15
      - playwright==1.66.0
      - hypothesis==6.177.0
      - dask==2026.11.0
      - distributed==2026.11.0
      - -e .
