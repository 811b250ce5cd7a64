name: isotropy
