// In-page navigation, below both the router (app.js) and the views that navigate: a view calls
// navigate(url); the router registers, once at start-up, the function that draws the new path.
let draw = () => {};

export function setRouter(route) {
  draw = route;
}

export function navigate(url) {
  history.pushState(null, "", url);
  draw();
}
