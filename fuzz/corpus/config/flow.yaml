run: {threaded: false}
track: {on_lost: passthrough, face: centre}
