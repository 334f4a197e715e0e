# binpick::sim — the sim component. Sources are added as the component is built.
