# binpick::pick — the pick component. Sources are added as the component is built.
