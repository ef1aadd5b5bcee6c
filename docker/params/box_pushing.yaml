# written with the nodes
