// The site header every page shares (brand, the pages with the current one marked, the token
// button), written around the page's own header content while the page is parsed: a classic
// script, not a module, so the header is never drawn late or without its current page.
(() => {
  const PAGES = [
    ["/", "Record"], ["/plan.html", "Plan"], ["/progress.html", "Progress"],
    ["/data.html", "Data"], ["/expert.html", "Expert"],
  ];
  const here = location.pathname.replace(/\/index\.html$/, "/");
  const script = document.currentScript;
  const header = script.parentElement;
  const brand = Object.assign(document.createElement("a"),
    { className: "brand", href: "/", textContent: "inhand" });
  const nav = document.createElement("nav");
  nav.className = "site";
  nav.setAttribute("aria-label", "Pages");
  for (const [href, name] of PAGES) {
    const link = Object.assign(document.createElement("a"), { href, textContent: name });
    if (href === here) link.setAttribute("aria-current", "page");
    nav.append(link);
  }
  const token = Object.assign(document.createElement("button"),
    { id: "token-button", type: "button", className: "quiet", textContent: "Set token" });
  header.prepend(brand, nav);
  script.replaceWith(token);
})();
