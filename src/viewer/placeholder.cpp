namespace crownlink::viewer {}
