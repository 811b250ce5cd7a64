name: sigma_min
