# binpick::eval — the eval component. Sources are added as the component is built.
