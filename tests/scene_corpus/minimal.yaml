mesh: {generate: [quad, 4, 4]}
