# binpick::detect — the detect component. Sources are added as the component is built.
