"""What a person looks at: camera framing, video, replay and figures."""
