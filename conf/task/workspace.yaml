name: workspace
