# binpick::model — the model component. Sources are added as the component is built.
